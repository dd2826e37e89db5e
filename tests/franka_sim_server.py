"""franka-sim (PyPI, a MuJoCo server speaking the Franka Control Interface) for the torque loop's
tests and for docs/franka.md: its own venv, an offline MJCF, the server on 127.0.0.1.

- ``ensure_venv()`` makes ``target/franka-sim/venv`` with ``franka-sim==VERSION`` (kept between
  runs: a second call only checks the marker file; ``$FRANKA_SIM_WHEEL`` names a wheel file to
  install instead of the index's);
- ``build_mjcf(python, out)`` turns the FR3 URDF the server ships (and serves to the client) into
  the MJCF the server simulates: meshes removed (the server would otherwise fetch a model from the
  network) and joint armature ``ARMATURE`` (at 0.1 the server's own hold servo vibrates at about
  300 Hz and the next client aborts with ``joint_velocity_violation``);
- ``Server`` starts ``franka_sim.FrankaSimServer`` bound to 127.0.0.1 on a free port (the package's
  own entry point binds 0.0.0.0), the communication-constraint enforcement on or off, and stops it
  by its PID.

As a script: ``python tests/franka_sim_server.py [--enforce-comm-constraints]`` starts a server,
prints its address and PID and serves until interrupted.
"""

from __future__ import annotations

import argparse
import atexit
import os
import signal
import socket
import subprocess
import sys
import time
import venv
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VERSION = "1.1.7"
ARMATURE = 0.3
#: How long the server may take from its start to accepting a client (MuJoCo compiles, settles).
READY_TIMEOUT_S = 60.0
#: The log line the server prints once its accept loop runs.
READY_LINE = "Server ready for new client connection"


def state_dir() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return target / "franka-sim"


def ensure_venv() -> Path:
    """The venv's python, with franka-sim==VERSION installed (once; a marker file says so)."""
    home = state_dir() / "venv"
    python = home / "bin" / "python"
    marker = home / f".franka-sim-{VERSION}"
    if python.exists() and marker.exists():
        return python
    venv.EnvBuilder(with_pip=True, clear=True).create(home)
    wheel = os.environ.get("FRANKA_SIM_WHEEL")
    requirement = wheel if wheel else f"franka-sim=={VERSION}"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", requirement],
                   check=True)
    marker.write_text(requirement + "\n")
    return python


#: Run by the venv's python: the shipped URDF without meshes, through MuJoCo, into an MJCF.
_MJCF_SCRIPT = r"""
import sys, xml.etree.ElementTree as ET
from pathlib import Path
import franka_sim, mujoco
urdf = Path(franka_sim.__file__).parent / "models" / "fr3.urdf"
tree = ET.parse(urdf)
for link in tree.getroot().iter("link"):
    for tag in ("visual", "collision"):
        for el in link.findall(tag):
            link.remove(el)
spec = mujoco.MjSpec.from_string(ET.tostring(tree.getroot(), encoding="unicode"))
for joint in spec.joints:
    joint.armature = float(sys.argv[2])
spec.compile()
Path(sys.argv[1]).write_text(spec.to_xml())
print(urdf)
"""


def build_mjcf(python: Path, out: Path) -> Path:
    """Writes the offline MJCF to ``out`` (kept when it exists) and returns the shipped URDF's path."""
    result = subprocess.run([str(python), "-c", _MJCF_SCRIPT, str(out), str(ARMATURE)],
                            check=True, capture_output=True, text=True)
    return Path(result.stdout.strip().splitlines()[-1])


#: Run by the venv's python: the server on 127.0.0.1, no gripper server (it would bind 0.0.0.0).
_SERVER_SCRIPT = r"""
import logging, sys
logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(name)s: %(message)s")
from franka_sim import FrankaSimServer
server = FrankaSimServer(host="127.0.0.1", port=int(sys.argv[1]), enable_gripper=False,
                         enforce_comm_constraints=sys.argv[2] == "1", enforce_motion_limits=False)
try:
    server.start()
finally:
    server.stop()
"""


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    """A franka-sim server on 127.0.0.1; ``with Server(...) as s:`` stops it by its PID on exit."""

    def __init__(self, enforce_comm_constraints: bool = False, log: Path | None = None):
        self.python = ensure_venv()
        work = state_dir()
        work.mkdir(parents=True, exist_ok=True)
        self.mjcf = work / f"fr3_armature{ARMATURE}.xml"
        self.urdf = build_mjcf(self.python, self.mjcf)
        self.port = free_port()
        self.address = f"127.0.0.1:{self.port}"
        self.log = log or work / f"server-{self.port}.log"
        env = dict(os.environ, FR3_MJCF=str(self.mjcf), PYTHONUNBUFFERED="1")
        env.pop("FRANKA_SIM_ENFORCE_COMM_CONSTRAINTS", None)
        with open(self.log, "w") as out:
            self.process = subprocess.Popen(
                [str(self.python), "-c", _SERVER_SCRIPT, str(self.port), "1" if enforce_comm_constraints else "0"],
                stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        self.pid = self.process.pid
        atexit.register(self.stop)
        try:
            self._wait_ready()
        except BaseException:
            self.stop()
            raise

    def _wait_ready(self) -> None:
        deadline = time.monotonic() + READY_TIMEOUT_S
        while time.monotonic() < deadline:
            if self.process.poll() is not None:
                raise RuntimeError(f"franka-sim exited with {self.process.returncode}:\n{self.log_text()}")
            if READY_LINE in self.log_text():
                return
            time.sleep(0.1)
        raise TimeoutError(f"franka-sim not ready after {READY_TIMEOUT_S} s:\n{self.log_text()}")

    def log_text(self) -> str:
        try:
            return self.log.read_text(errors="replace")
        except OSError:
            return ""

    def stop(self) -> None:
        """SIGTERM to the server's PID, SIGKILL after 10 s (also at the interpreter's exit)."""
        if self.process.poll() is not None:
            return
        os.kill(self.pid, signal.SIGTERM)
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.kill(self.pid, signal.SIGKILL)
            self.process.wait(timeout=10)

    def __enter__(self) -> "Server":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--enforce-comm-constraints", action="store_true",
                        help="abort a motion after 20 lost command cycles, as the real FCI does")
    args = parser.parse_args()
    with Server(enforce_comm_constraints=args.enforce_comm_constraints) as server:
        print(f"franka-sim {VERSION} on {server.address} (pid {server.pid}, log {server.log}); "
              f"Ctrl+C stops it", flush=True)
        try:
            server.process.wait()
        except KeyboardInterrupt:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main())
