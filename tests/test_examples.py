"""The programs in examples/ run as a newcomer runs them (from any directory), at the smallest
size their options allow, and do what they say."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from osmc_paths import ROOT

EXAMPLES = ROOT / "examples"
#: A hard stop for a hung example; CI's --durations shows what each took.
EXAMPLE_TIMEOUT_S = 120


def run(name: str, *args: str, cwd: Path) -> str:
    r = subprocess.run([sys.executable, str(EXAMPLES / name), *args], cwd=cwd, capture_output=True, text=True,
                       timeout=EXAMPLE_TIMEOUT_S, env=dict(os.environ, MPLBACKEND="Agg"))
    assert r.returncode == 0, f"{name}: exit {r.returncode}\n{r.stdout}\n{r.stderr}"
    return r.stdout


def png(path: Path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_every_example_is_tested():
    tested = set(re.findall(r'run\("([a-z_0-9]+\.py)"', Path(__file__).read_text()))
    assert {p.name for p in EXAMPLES.glob("*.py")} == tested


def test_panda(tmp_path: Path):
    out = run("panda.py", "--out", "figures", "--duration", "3", cwd=tmp_path)
    held = float(re.search(r"the hand held to ([\d.e+-]+) m", out).group(1))
    assert held < 1e-6, out
    for f in ("panda_swivel.png", "panda_swivel_poses.png"):
        assert png(tmp_path / "figures" / f)
    assert (tmp_path / "figures" / "panda_swivel.mcap").stat().st_size > 0


def test_mujoco_loop(tmp_path: Path):
    pytest.importorskip("mujoco")
    out = run("mujoco_loop.py", "--duration", "2", cwd=tmp_path)
    m = re.search(r"swivel ([+-][\d.]+) rad of \+0\.300, the hand moved at most ([\d.e+-]+) m", out)
    assert m, out
    assert abs(float(m.group(1)) - 0.3) < 0.01 and float(m.group(2)) < 1e-3, out


def test_train_xarm7(tmp_path: Path):
    pytest.importorskip("torch")
    out = run("train_xarm7.py", "--out", "model", "--steps", "100", cwd=tmp_path)
    assert (tmp_path / "model" / "model.safetensors").is_file()
    assert (tmp_path / "model" / "evaluation.json").is_file()
    assert re.search(r"median [\d.]+°, 95 % [\d.]+°", out) and "τ − g" in out, out


def test_sweep(tmp_path: Path):
    out = run("sweep.py", "--samples", "3", "--out", "figures", cwd=tmp_path)
    assert re.search(r"3 runs: coupling per rad median [\d.e+-]+", out), out
    assert png(tmp_path / "figures" / "sweep.png")
