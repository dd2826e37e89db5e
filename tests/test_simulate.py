"""osmc.simulate: a scenario file run from Python returns the logged arrays and the metrics;
bad scenarios raise the documented exception classes with the culprit named."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import osmc

ROOT = Path(__file__).resolve().parents[1]
PASSIVE = ROOT / "scenarios" / "p_passive_3dof.toml"
INTERLEAVED = ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml"

#: Largest relative energy drift of the passive RK4 run over 0.5 s at 1 ms.
ENERGY_DRIFT_TOL = 1e-8


def test_passive_run_returns_arrays_and_conserves_energy(tmp_path):
    out = tmp_path / "passive.mcap"
    run = osmc.simulate(PASSIVE, out=out, duration=0.5)
    assert run["name"] == "p_passive_3dof"
    assert run["dims"] == (3, 1, 2)
    assert run["failure"] is None
    assert Path(run["log"]) == out and out.stat().st_size > 0
    arrays = run["arrays"]
    t, q, energy = arrays["t"][:, 0], arrays["q"], arrays["energy"]
    assert q.shape == (len(t), 3) and energy.shape == (len(t), 3)
    assert t[0] == 0.0 and abs(t[-1] - 0.5) < 1e-9
    assert np.ptp(q[:, 0]) > 0.1, "the arm must fall"
    total = energy[:, 2]
    scale = 3 * 1.0 * 9.81 * 1.0  # m_total g L of the thesis robot
    assert np.max(np.abs(total - total[0])) / scale < ENERGY_DRIFT_TOL
    assert isinstance(run["metrics"], dict)


def test_model_scenario_runs_with_the_shipped_model():
    run = osmc.simulate(INTERLEAVED, duration=0.3)
    assert run["failure"] is None
    assert run["arrays"]["xi"].shape[1] == 2
    assert np.all(np.isfinite(run["arrays"]["tau"]))


def test_bad_scenarios_raise_named_errors(tmp_path):
    with pytest.raises(osmc.OsmcFileError) as e:
        osmc.simulate(tmp_path / "missing.toml")
    assert isinstance(e.value, OSError) and "missing.toml" in str(e.value)
    bad = tmp_path / "bad.toml"
    bad.write_text(PASSIVE.read_text().replace('kind = "passive"', 'kind = "passive"\nbogus = 1').replace(
        "../models", str(ROOT / "models")))
    with pytest.raises(osmc.OsmcValueError) as e:
        osmc.simulate(bad)
    assert isinstance(e.value, ValueError) and "bogus" in str(e.value) and "bad.toml" in str(e.value)
    with pytest.raises(osmc.OsmcValueError, match="duration"):
        osmc.simulate(PASSIVE, duration=-1.0)
