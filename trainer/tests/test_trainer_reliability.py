"""Reliability of the trainer: an interrupted training leaves --out as it was and its partial
outputs visibly incomplete; bad input (a file as --out, a non-UTF-8 config, lr_final > lr,
a NaN model to evaluate) exits 2 with a clear message."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from osmc_trainer.config import ConfigError, TrainConfig

from conftest import run_cli

ROOT = Path(__file__).resolve().parents[2]

CONFIG = """
name = "rel"
urdf = "models/urdf/planar3.urdf"
task = "x"
metric = "identity"
hidden = [8, 4]
epochs = {epochs}
steps_per_epoch = 5
samples_per_epoch = 64
val_samples = 64
eval_samples = 100
threads = 1
# What these tests check is the handling of outputs and input; a 100000-epoch run would otherwise
# compile its step first (compile = "auto"), a minute of nothing to interrupt on a cold cache.
compile = "off"
"""
# The config files are written outside the repository: their URDF path is absolute (a relative
# path in a config resolves against the config file).
CONFIG = CONFIG.replace('"models/urdf/', f'"{ROOT}/models/urdf/')


def _config(tmp_path: Path, epochs: int = 2) -> Path:
    p = tmp_path / "c.toml"
    p.write_text(CONFIG.format(epochs=epochs))
    return p


def test_lr_final_above_lr_is_refused(tmp_path):
    with pytest.raises(ConfigError, match="lr_final"):
        TrainConfig.load(_config(tmp_path), ["lr=1e-3", "lr_final=1e-2"])
    TrainConfig.load(_config(tmp_path), ["lr=1e-3", "lr_final=1e-4"])


def test_out_pointing_at_a_file_exits_2(tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep me")
    res = run_cli("train", str(_config(tmp_path)), "--out", str(f), "--quiet")
    assert res.returncode == 2, res.stderr
    assert "is not a directory" in res.stderr
    assert f.read_text() == "keep me"


def test_non_utf8_config_exits_2(tmp_path):
    p = tmp_path / "latin1.toml"
    p.write_bytes(CONFIG.format(epochs=1).encode() + b'# caf\xe9\n')
    res = run_cli("train", str(p), "--out", str(tmp_path / "o"), "--quiet")
    assert res.returncode == 2, res.stderr
    assert "not UTF-8" in res.stderr


def test_evaluate_on_a_nan_model_exits_2(tmp_path):
    from safetensors import safe_open
    from safetensors.numpy import load_file, save_file

    src = ROOT / "models" / "m2_3dof_xy_identity" / "model.safetensors"
    with safe_open(str(src), framework="numpy") as f:
        meta = f.metadata()
    tensors = load_file(str(src))
    tensors["layers.0.weight"] = tensors["layers.0.weight"].copy()
    tensors["layers.0.weight"][0, 0] = np.nan
    bad = tmp_path / "model.safetensors"
    save_file(tensors, str(bad), metadata=meta)
    res = run_cli("evaluate", str(bad), "--no-figures")
    assert res.returncode == 2, res.stderr
    assert "layers.0.weight" in res.stderr and "not finite" in res.stderr
    assert not (tmp_path / "evaluation.json").exists()


def test_a_completed_run_replaces_the_old_folder_whole(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "evaluation.json").write_text("from an older run")  # a previous output, with its manifest
    (out / "manifest.json").write_text('{"written_by": "osmc_trainer train", "files": ["evaluation.json"]}')
    res = run_cli("train", str(_config(tmp_path)), "--out", str(out), "--quiet", "--no-eval")
    assert res.returncode == 0, res.stderr
    assert not (out / "evaluation.json").exists()
    assert {"config.toml", "log.csv", "model.safetensors"} <= {p.name for p in out.iterdir()}
    assert not (out / "INCOMPLETE.txt").exists()
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~mask  # not mkdtemp's private 0700
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml", "o"]


def test_an_interrupted_run_leaves_out_as_it_was_and_marks_the_rest_incomplete(tmp_path):
    out = tmp_path / "o"
    out.mkdir()
    (out / "model.safetensors").write_text("the old model")
    (out / "config.toml").write_text("the old config")
    (out / "manifest.json").write_text('{"written_by": "osmc_trainer train", "files": ["config.toml", "model.safetensors"]}')
    env = dict(os.environ, PYTHONPATH=str(ROOT / "trainer" / "src"))
    p = subprocess.Popen([sys.executable, "-m", "osmc_trainer", "train", str(_config(tmp_path, epochs=100000)), "--out", str(out), "--quiet"],
                         cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until training has written its first log rows
        staged = [d for d in tmp_path.iterdir() if d.name.endswith(".partial") and (d / "log.csv").exists()]
        if staged and len((staged[0] / "log.csv").read_text().splitlines()) > 2:
            break
        time.sleep(0.1)
    else:
        p.kill()
        pytest.fail("training did not start")
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert (out / "model.safetensors").read_text() == "the old model"
    assert (out / "config.toml").read_text() == "the old config"
    inc = tmp_path / "o.incomplete"
    assert "INCOMPLETE" in (inc / "INCOMPLETE.txt").read_text()
    assert "interrupted" in (inc / "INCOMPLETE.txt").read_text()
    assert (inc / "log.csv").exists()
    assert not [d for d in tmp_path.iterdir() if d.name.endswith(".partial")]
    shutil.rmtree(inc)


def test_a_urdf_nested_20000_deep_exits_2_not_a_segfault(tmp_path):
    deep = tmp_path / "deep.urdf"
    deep.write_text('<robot name="r">' + "<a>" * 20000 + "</a>" * 20000 + "</robot>")
    p = tmp_path / "c.toml"
    p.write_text(CONFIG.format(epochs=1).replace(f"{ROOT}/models/urdf/planar3.urdf", str(deep)))
    res = run_cli("train", str(p), "--out", str(tmp_path / "o"), "--quiet")
    assert res.returncode == 2, res.stderr
    assert "nested more than" in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.toml", "deep.urdf"]  # nothing half-written
