"""End-to-end: osmc-franka runs a controller of this library in the Franka torque loop, over the
Franka Control Interface, against franka-sim (a MuJoCo server speaking the protocol; its venv,
offline MJCF and the server on 127.0.0.1 come from ``franka_sim_server.py``).

The run is scenario (h): the robot first moves to the scenario's start (``--move-to-start``: the
server's own start pose has joints 1 and 3 aligned, where J_a is singular), then the hand holds
its pose while the elbow's swivel angle swings out by 0.4 rad and back under projected OSMC,
4.5 s at 1 kHz on the robot's clock. What is checked comes
from the robot's own state stream as the log keeps it: the hand's position (``O_T_EE``), the
robot's ``control_command_success_rate``, and ξ against its set point. The server runs with its
communication-constraint enforcement off (docs/franka.md has the enforced run's command); the
server is stopped by its PID also when a test fails.
"""

from __future__ import annotations

import json
import subprocess

import numpy as np
import pytest
from franka_sim_server import Server
from osmc_paths import ROOT, osmc_franka_binary

SCENARIO = ROOT / "scenarios" / "h_franka_swivel_hold.toml"
#: The hand may move this far from where it started while the elbow swings (m). Measured: 3.7 to
#: 5.0 mm over 8 runs on a loaded 2-core machine, from the model error the loop cannot see (the
#: server's joint armature, 0.3 kg m² on every joint, is not in the URDF the controller runs on),
#: the joints' Coulomb friction, and the cycles lost under load (a lost torque cycle is held).
HAND_TOLERANCE = 0.008
#: ξ within this of its set point at the end of each hold (rad). Measured: 0.02–0.03, where the
#: joints' Coulomb friction (0.2 N m each in the URDF) holds ξ against its 50 N m/rad stiffness.
XI_TOLERANCE = 0.05
#: The swing the schedule asks for (rad), and how much of it ξ must reach.
SWING = 0.4
#: The robot's command success rate (enforcement off: judged, not enforced).
SUCCESS_RATE_MIN = 0.9
#: The robot time the hand is held for at least (s).
HELD_FOR = 3.0
RUN_TIMEOUT_S = 60


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    with Server(enforce_comm_constraints=False, log=tmp_path_factory.mktemp("franka_sim") / "server.log") as s:
        yield s


def osmc_franka(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(osmc_franka_binary()), *args], capture_output=True, text=True,
                          timeout=RUN_TIMEOUT_S, cwd=ROOT)


def read_log(path):
    from mcap.reader import make_reader

    topics: dict[str, list[dict]] = {"/state": [], "/franka": []}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=list(topics)):
            topics[channel.topic].append(json.loads(message.data))
    return topics


def test_dry_run_reads_the_robot_and_commands_nothing(server):
    # On the robot's state: franka-sim starts with q2 = 0, joints 1 and 3 aligned, where the
    # controller refuses J_a = [J; N] as singular; the dry run says so after the model.
    o = osmc_franka("run", str(SCENARIO), "--robot", server.address, "--no-realtime", "--dry-run")
    assert o.returncode == 1, o.stdout + o.stderr
    assert f"URDF served by {server.address}" in o.stdout, o.stdout
    assert "tip link8" in o.stdout, o.stdout
    assert "controller: projected_osmc" in o.stdout, o.stdout
    assert "on the robot's state" in o.stderr and "singular" in o.stderr, o.stderr
    # From the scenario's start, where --move-to-start would take the robot.
    o = osmc_franka("run", str(SCENARIO), "--robot", server.address, "--no-realtime", "--dry-run",
                    "--move-to-start")
    assert o.returncode == 0, o.stdout + o.stderr
    assert "would move from q = " in o.stdout, o.stdout
    assert "commanded (limited)" in o.stdout, o.stdout
    assert "Motion started" not in server.log_text(), "a dry run started a motion"


def test_elbow_swings_while_the_hand_holds(server, tmp_path):
    log = tmp_path / "franka.mcap"
    o = osmc_franka("run", str(SCENARIO), "--robot", server.address, "--no-realtime", "--move-to-start",
                    "--out", str(log), "--json")
    assert o.returncode == 0, o.stderr + server.log_text()[-3000:]
    summary = json.loads(o.stdout)
    print(o.stderr)
    assert summary["status"] == "ok", summary
    topics = read_log(log)
    franka, state = topics["/franka"], topics["/state"]
    t = np.array([s["t"] for s in franka])
    assert t[-1] >= HELD_FOR, f"ran {t[-1]} s of robot time"
    assert len(t) >= 0.95 * 1000 * t[-1], f"{len(t)} callbacks in {t[-1]} s: not 1 kHz"

    hand = np.array([s["hand"] for s in franka])
    deviation = np.linalg.norm(hand - hand[0], axis=1).max()
    assert deviation <= HAND_TOLERANCE, f"the hand moved {deviation * 1e3:.2f} mm"

    rate = np.array([s["success_rate"] for s in franka])
    judged = rate[t >= 0.2]
    assert judged.min() >= SUCCESS_RATE_MIN, f"control_command_success_rate fell to {judged.min()}"

    xi = np.array([s["xi"][0] for s in state])
    xi_set = np.array([s["xi_set"][0] for s in state])
    ts = np.array([s["t"] for s in state])
    assert xi.max() - xi[0] >= 0.9 * SWING, f"xi swung {xi.max() - xi[0]:.3f} rad of {SWING}"
    # At its set point at the end of the swing out (t in [2.0, 2.25) s, before the swing back at
    # 2.3 s) and back at the end.
    out = (ts >= 2.0) & (ts < 2.25)
    assert np.abs(xi[out] - xi_set[out]).max() <= XI_TOLERANCE, np.abs(xi[out] - xi_set[out]).max()
    assert abs(xi[-1] - xi_set[-1]) <= XI_TOLERANCE, (xi[-1], xi_set[-1])
    assert summary["callback_time"]["count"] == len(t)
