"""Reliability, end to end: after a divergence, an interrupt, a crash and a full disk, the MCAP
file that ``--out`` names opens in the standard reader (``mcap.reader.make_reader``) — the
run's own finished log, or the previous one left untouched (docs/logs.md, "What you find
after")."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import pytest
from osmc_paths import osmc_binary

ROOT = Path(__file__).resolve().parents[1]


SCENARIO = """
name = "rel"
duration = {duration}
[robot]
links = 3
task = "x"
[coordinates]
analytic = "joint_subset"
joints = [2, 3]
[controller]
kind = "augmented_impedance"
stiffness_x = {k}
stiffness_xi = {k}
damping_ratio = {zeta}
[initial]
q0 = [1.2, 0.6, 0.4]
[[schedule]]
t = 0.01
dx = [0.05]
"""


def scenario(tmp_path: Path, duration: float = 0.5, k: float = 50.0, zeta: float = 0.7) -> Path:
    p = tmp_path / "rel.toml"
    p.write_text(SCENARIO.format(duration=duration, k=k, zeta=zeta))
    return p


def read_status(path: Path) -> dict:
    """Every message through the standard reader; returns the /status message."""
    from mcap.reader import make_reader

    status = None
    with path.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        for _schema, channel, message in reader.iter_messages():
            msg = json.loads(message.data)
            if channel.topic == "/status":
                status = msg
    assert status is not None
    return status


def run(args: list[str], cwd: Path, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([str(osmc_binary()), *args], cwd=cwd, capture_output=True, text=True, **kw)


def test_divergence_leaves_a_readable_failed_log(tmp_path: Path):
    sc = scenario(tmp_path, k=1e8, zeta=0.0)
    res = run(["simulate", str(sc), "--out", "d.mcap"], tmp_path)
    assert res.returncode == 1, res.stderr
    st = read_status(tmp_path / "d.mcap")
    assert st["status"] == "failed" and "t =" in st["reason"]


def _start_long(tmp_path: Path, out: str) -> subprocess.Popen:
    sc = scenario(tmp_path, duration=5000.0)
    p = subprocess.Popen([str(osmc_binary()), "simulate", str(sc), "--out", out], cwd=tmp_path,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # until the temporary has grown: the loop is running
        if any(f.name.endswith(".partial") and f.stat().st_size > 200_000 for f in tmp_path.iterdir()):
            break
        time.sleep(0.05)
    return p


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_leaves_a_readable_interrupted_log(tmp_path: Path, sig, code):
    p = _start_long(tmp_path, "i.mcap")
    p.send_signal(sig)
    _, err = p.communicate(timeout=30)
    assert p.returncode == code, err
    st = read_status(tmp_path / "i.mcap")
    assert st["status"] == "interrupted", st
    assert signal.Signals(sig).name in st["reason"]
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".partial")]


def _previous_log(tmp_path: Path, name: str) -> Path:
    res = run(["simulate", str(scenario(tmp_path)), "--out", name, "--duration", "0.1"], tmp_path)
    assert res.returncode == 0, res.stderr
    return tmp_path / name


def test_crash_leaves_the_previous_log_untouched(tmp_path: Path):
    out = _previous_log(tmp_path, "c.mcap")
    before = out.read_bytes()
    p = _start_long(tmp_path, "c.mcap")
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=30)
    assert p.returncode == -signal.SIGKILL
    assert out.read_bytes() == before
    assert read_status(out)["status"] == "ok"
    # The killed run's temporary is what docs/logs.md says is left for `mcap recover`.
    assert [f for f in tmp_path.iterdir() if f.name.startswith(".c.mcap.") and f.name.endswith(".partial")]


def test_full_disk_names_the_cause_and_keeps_the_previous_log(tmp_path: Path):
    out = _previous_log(tmp_path, "f.mcap")
    before = out.read_bytes()
    sc = scenario(tmp_path, duration=20.0)
    # RLIMIT_FSIZE with SIGXFSZ ignored: writes fail with EFBIG, the path of ENOSPC.
    cmd = f"trap '' XFSZ; ulimit -f {len(before) // 512 + 8}; exec '{osmc_binary()}' simulate '{sc}' --out f.mcap"
    res = subprocess.run(["sh", "-c", cmd], cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 1, res.stderr
    assert "os error" in res.stderr and "f.mcap" in res.stderr
    assert out.read_bytes() == before
    assert read_status(out)["status"] == "ok"
    assert not [f for f in tmp_path.iterdir() if f.name.endswith(".partial")]
