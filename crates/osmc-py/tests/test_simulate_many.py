"""osmc.simulate_many (osmc-sim's sweep): the table's rows are the single runs'
metrics, in the order of the configurations; bad input is refused by name; the table
plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"
#: The first ξ jump of (b) is at 4 s and settles within 2 s.
DURATION = 6.5
#: The table's properties do not depend on the integration step: the runs below take the
#: scenario at 5 ms (its own 1 ms is the thesis's, for the report), a fifth of the steps.
FAST_STEP = "step = 0.005"


@pytest.fixture
def fast(tmp_path):
    """Scenario (b) with the coarser step, its model path made absolute."""
    text = SCENARIO.read_text().replace("step = 0.001", FAST_STEP)
    text = text.replace('"../models/', f'"{ROOT}/models/')
    path = tmp_path / "b_fast.toml"
    path.write_text(text)
    return path


def test_rows_are_the_single_runs(tmp_path, fast):
    t = osmc.simulate_many(fast, samples=3, spread=0.1, seed=2, jobs=2, duration=DURATION)
    assert t["q0"].shape == (3, 3) and t["ok"].all() and t["jobs"] == 2
    assert t["reason"] == ["", "", ""]
    # Given explicitly, the same configuration gives the same row, on one thread.
    again = osmc.simulate_many(fast, q0=t["q0"][2:], duration=DURATION, jobs=1)
    np.testing.assert_array_equal(again["coupling_per_rad"], t["coupling_per_rad"][2:])
    # Row 1 is what osmc.simulate reports for that start.
    text = fast.read_text()
    start = text[text.index("[initial]"):text.index("[[schedule]]")]
    single = tmp_path / "row1.toml"
    single.write_text(text.replace(start, f"[initial]\nq0 = {t['q0'][1].tolist()}\n\n"))
    run = osmc.simulate(single, duration=DURATION)
    phase = next(p for p in run["metrics"]["phases"] if p["kind"] == "self_only")
    assert t["coupling_per_rad"][1] == pytest.approx(phase["peak_task_deviation"] / phase["joint_travel"], rel=1e-12)
    assert t["left_domain"][1] in (0.0, 1.0)


def test_bad_input_is_refused_by_name(tmp_path):
    with pytest.raises(osmc.OsmcValueError, match=r"q0: expected shape \(K, 3\)"):
        osmc.simulate_many(SCENARIO, q0=np.zeros((2, 2)))
    with pytest.raises(osmc.OsmcValueError, match="q0.*not finite"):
        osmc.simulate_many(SCENARIO, q0=np.full((1, 3), np.nan))
    with pytest.raises(osmc.OsmcValueError, match="samples: must be at least 1"):
        osmc.simulate_many(SCENARIO, samples=0)
    with pytest.raises(osmc.OsmcValueError, match="spread"):
        osmc.simulate_many(SCENARIO, spread=-1.0)
    with pytest.raises(osmc.OsmcValueError, match="seed: expected a non-negative integer, got -1"):
        osmc.simulate_many(SCENARIO, seed=-1)
    with pytest.raises(osmc.OsmcValueError, match="duration"):
        osmc.simulate_many(SCENARIO, duration=0.0)
    with pytest.raises(osmc.OsmcFileError, match="not found"):
        osmc.simulate_many(tmp_path / "missing.toml")
    # Past the limit: refused before the draws are allocated (once an out-of-memory abort).
    with pytest.raises(osmc.OsmcValueError, match="MAX_SWEEP_RUNS"):
        osmc.simulate_many(SCENARIO, samples=10**11)
    # A model that does not load fails the call, not every row.
    junk = tmp_path / "junk.safetensors"
    junk.write_text("not a model")
    with pytest.raises(osmc.OsmcError, match="junk.safetensors"):
        osmc.simulate_many(SCENARIO, samples=2, model=junk, duration=0.5)


def test_a_sweep_table_plots(tmp_path, fast):
    pytest.importorskip("matplotlib")
    from osmc import plot

    t = osmc.simulate_many(fast, samples=4, spread=0.1, duration=DURATION)
    csv = tmp_path / "sweep.csv"
    cols = ["run", "q0_1", "q0_2", "q0_3", "status", "coupling_per_rad", "peak_task_deviation", "peak_self_deviation",
            "max_settling_time", "left_domain", "wall_s", "reason"]
    lines = [",".join(cols)]
    for k in range(4):
        lines.append(",".join([str(k), *map(repr, t["q0"][k].tolist()), "ok",
                               *(repr(float(t[c][k])) for c in cols[5:10]), repr(float(t["wall_time"][k])), '""']))
    csv.write_text("\n".join(lines) + "\n")
    table = plot.read_sweep(csv)
    np.testing.assert_array_equal(table["coupling_per_rad"], t["coupling_per_rad"])
    out = tmp_path / "sweep.png"
    assert plot.main([str(csv), "-o", str(out)]) == 0
    assert out.stat().st_size > 10_000
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    assert plot.main([str(bad)]) == 2
