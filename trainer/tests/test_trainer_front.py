"""The accuracy–cost front (`osmc_trainer front`) and copying a trained model (`osmc_trainer copy`):
the multiply–add counts the runtime's sweeps perform, a front of two tiny architectures against a
reference with its table, JSON and figure, and a copied model whose recorded URDF paths still point at
the same files from another depth."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import osmc
from osmc_trainer.config import ConfigError
from osmc_trainer.front import macs, no_worse, parse_hidden, run_front, widths_of

from conftest import run_cli

ROOT = Path(__file__).resolve().parents[2]
PANDA_CONFIG = ROOT / "trainer" / "configs" / "panda_pose_inverse_mass.toml"
M1_CONFIG = ROOT / "trainer" / "configs" / "m1_2dof_x_identity.toml"
TINY = ["epochs=1", "steps_per_epoch=2", "samples_per_epoch=50", "val_samples=20", "eval_samples=50", "threads=1", "compile=off"]


def test_multiply_adds_follow_the_runtime_accumulation():
    # V = 3·64 + 64·64 + 64·64 + 64·2 = 8512; n = 3 ≤ 4 accumulates forwards: 1 + n columns.
    assert macs([3, 64, 64, 64, 2]) == {"phi": 8512, "phi_n": 4 * 8512, "phi_n_rate": 7 * 8512}
    # The thesis's model 5: 532 480 multiply–adds per φ + N, 1/15.6 of it for the compact one.
    assert macs([3, 512, 256, 2])["phi_n"] == 532_480
    # n = 7 > 4 with r = 1 < n: a value pass and one reverse row.
    v = 7 * 48 + 48 * 48 * 2 + 48
    assert macs([7, 48, 48, 48, 1]) == {"phi": v, "phi_n": 2 * v, "phi_n_rate": 15 * v}


def test_hidden_lists_are_parsed_and_bad_ones_named():
    assert parse_hidden("64, 64,64") == [64, 64, 64]
    for bad in ("", "64,a", "0,8", "-3"):
        with pytest.raises(ConfigError, match="--hidden"):
            parse_hidden(bad)


def _trained(tmp_path: Path, hidden: str, config: Path = PANDA_CONFIG) -> Path:
    out = tmp_path / "ref"
    res = run_cli("train", config, "--set", f"hidden=[{hidden}]", *sum((["--set", t] for t in TINY), []), "--quiet", "--out", out)
    assert res.returncode == 0, res.stderr
    return out


def test_a_front_against_a_reference(tmp_path):
    ref = _trained(tmp_path, "16", M1_CONFIG)
    out = tmp_path / "front"
    # One architecture trained in a child process (each pays the torch import), the reference beside it.
    doc = run_front(M1_CONFIG, [[4, 4, 4]], out, reference=ref, overrides=TINY, jobs=1, timing=True, progress=False)
    assert [p["widths"] for p in doc["points"]] == [[2, 4, 4, 4, 1]]
    assert doc["reference"]["widths"] == [2, 16, 1]
    for p in [doc["reference"], *doc["points"]]:
        assert p["macs_phi_n"] == macs(p["widths"])["phi_n"]
        assert p["us_phi_n_f64"] > 0 and p["us_phi_n_f32"] > 0
        assert p["xi_p95"] is None  # r = 1: no ξ-vs-ξ angle
        assert np.isfinite([p["median"], p["p95"], p["loss"]]).all()
    # The verdict is the four statistics against the reference's, computed again here.
    for p in doc["points"]:
        assert p["no_worse"] == (p["median"] <= doc["reference"]["median"] and p["p95"] <= doc["reference"]["p95"]
                                 and p["loss"] <= doc["reference"]["loss"])
    assert json.loads((out / "front.json").read_text()) == doc
    assert (out / "front.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # A second call trains nothing: the architecture is a finished output.
    before = (out / "h4-4-4" / "model.safetensors").stat().st_mtime_ns
    res = run_cli("front", M1_CONFIG, "--hidden", "4,4,4", "--out", out, "--reference", ref, "--no-timing",
                  *sum((["--set", t] for t in TINY), []))
    assert res.returncode == 0, res.stderr
    assert before == (out / "h4-4-4" / "model.safetensors").stat().st_mtime_ns
    assert "| 2→4→4→4→1 |" in res.stdout and "| 2→16→1 |" in res.stdout and "reference" in res.stdout
    assert run_cli("front", M1_CONFIG, "--hidden", "4,x", "--out", out).returncode == 2


def test_no_worse_needs_every_statistic():
    class P:
        def __init__(self, median, p95, xi, loss):
            self.median, self.p95, self.xi_p95, self.loss = median, p95, xi, loss

    base = P(1.0, 5.0, 7.0, 1e-3)
    assert no_worse(P(1.0, 5.0, 7.0, 1e-3), base)
    assert not no_worse(P(0.5, 4.0, 7.1, 1e-4), base)  # ξ-vs-ξ alone decides
    assert not no_worse(P(0.5, 5.1, 6.0, 1e-4), base)
    assert no_worse(P(0.5, 4.0, None, 1e-4), base)  # r = 1: no ξ-vs-ξ to compare


def test_a_copied_model_records_the_same_urdf_from_its_new_place(tmp_path):
    src = _trained(tmp_path, "8")
    dst = tmp_path / "deeper" / "still" / "copy"
    res = run_cli("copy", src, dst)
    assert res.returncode == 0, res.stderr
    original, copied = osmc.Coordinates.load(str(src / "model.safetensors")), osmc.Coordinates.load(str(dst / "model.safetensors"))
    q = np.linspace(-0.5, 0.5, 7)
    np.testing.assert_array_equal(original.jacobian(q), copied.jacobian(q))
    meta = copied.metadata
    assert (dst / meta["robot"]["urdf"]).resolve() == (ROOT / "models" / "urdf" / "panda.urdf").resolve()
    assert (dst / meta["training"]["config"]["urdf"]).resolve() == (ROOT / "models" / "urdf" / "panda.urdf").resolve()
    assert widths_of(dst / "model.safetensors") == [7, 8, 1]
    # Nothing but a training output is copied, and an occupied target is left alone.
    (tmp_path / "stray").mkdir()
    (tmp_path / "stray" / "notes.txt").write_text("x")
    assert run_cli("copy", tmp_path / "stray", tmp_path / "x").returncode == 2
    assert run_cli("copy", src, tmp_path / "stray").returncode == 2
    assert (tmp_path / "stray" / "notes.txt").read_text() == "x"
