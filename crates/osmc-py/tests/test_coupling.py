"""osmc.coupling_per_rad (osmc-sim's coupling.rs): the one definition of the task deviation per
radian of self-motion — the sweep's column, a run's metrics and a hand-made phase list agree;
phases that barely moved are skipped at the named threshold; bad phases are refused by name."""

from __future__ import annotations

from pathlib import Path

import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"
#: The first ξ jump of (b) is at 4 s and settles within 2 s.
DURATION = 6.5


def phase(kind: str, dev: float, travel: float) -> dict:
    return {"kind": kind, "peak_task_deviation": dev, "joint_travel": travel}


def test_the_largest_ratio_over_the_self_only_phases_that_moved():
    t = osmc.COUPLING_MIN_TRAVEL_RAD
    assert t == 0.05
    phases = [phase("initial", 1.0, 1.0), phase("self_only", 0.02, 0.5), phase("task_only", 9.0, 1.0),
              phase("self_only", 0.03, 0.4), phase("self_only", 0.01, t)]
    assert osmc.coupling_per_rad(phases) == pytest.approx(0.03 / 0.4, rel=1e-15)
    assert osmc.coupling_per_rad({"phases": phases}) == osmc.coupling_per_rad(phases)
    assert osmc.coupling_per_rad([]) is None
    assert osmc.coupling_per_rad([phase("self_only", 0.1, 0.5 * t)]) is None


def test_a_run_and_the_sweep_agree():
    run = osmc.simulate(SCENARIO, duration=DURATION)
    value = osmc.coupling_per_rad(run["metrics"])
    selfp = [p for p in run["metrics"]["phases"] if p["kind"] == "self_only"]
    assert selfp and value == max(p["peak_task_deviation"] / p["joint_travel"] for p in selfp)
    sweep = osmc.simulate_many(SCENARIO, samples=1, duration=DURATION, jobs=1)
    assert sweep["coupling_per_rad"][0] == pytest.approx(value, rel=1e-12)


def test_bad_phases_are_refused_by_name():
    with pytest.raises(osmc.OsmcValueError, match=r"phases\[1\]: no \"joint_travel\""):
        osmc.coupling_per_rad([phase("task_only", 0.0, 0.0), {"kind": "self_only", "peak_task_deviation": 0.1}])
    with pytest.raises(osmc.OsmcValueError, match=r"phases\[0\]\.peak_task_deviation: expected a number"):
        osmc.coupling_per_rad([phase("self_only", "big", 1.0)])
    with pytest.raises(osmc.OsmcValueError, match="no \"phases\""):
        osmc.coupling_per_rad({"steps": 3})
