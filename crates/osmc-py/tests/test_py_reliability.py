"""Reliability in the Python API: Ctrl-C reaches long calls, allocation failure is MemoryError,
a deep URDF is an error (not a segfault), overflowing or unstable inputs are refused, and
``osmc.simulate`` refuses non-regular ``out`` targets. The signal and memory cases run in a
subprocess (a crash there must not take pytest with it)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import osmc

ROOT = Path(__file__).resolve().parents[3]

SCENARIO = """
name = "pyrel"
duration = {duration}
[robot]
links = 3
task = "x"
[coordinates]
analytic = "joint_subset"
joints = [2, 3]
[controller]
kind = "augmented_impedance"
stiffness_x = 50.0
stiffness_xi = 5.0
damping_ratio = 0.7
[initial]
q0 = [1.2, 0.6, 0.4]
"""


def run_python(code: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True, timeout=timeout)


#: Sends SIGINT to the process after `delay` s, as Ctrl-C would; prints how long the call
#: took to stop after the signal.
INTERRUPT = """
import os, signal, threading, time, sys
import numpy as np
import osmc
sent = []
def fire():
    time.sleep({delay})
    sent.append(time.monotonic())
    os.kill(os.getpid(), signal.SIGINT)
threading.Thread(target=fire, daemon=True).start()
t0 = time.monotonic()
try:
    {call}
    print("FINISHED", time.monotonic() - t0)
except KeyboardInterrupt:
    print("INTERRUPTED", time.monotonic() - sent[0])
"""


def interrupted_after(call: str, delay: float = 0.5) -> float:
    res = run_python(INTERRUPT.format(delay=delay, call=call))
    assert res.returncode == 0, res.stderr
    word, secs = res.stdout.split()
    assert word == "INTERRUPTED", f"{call} was not interrupted: {res.stdout} {res.stderr}"
    return float(secs)


def test_ctrl_c_interrupts_an_endless_sampler():
    lag = interrupted_after('osmc.PlanarChain([1.0, 1.0, 1.0]).sample_configurations(5, threshold=100, max_draws=2**40)')
    assert lag < 1.0


def test_ctrl_c_interrupts_large_batched_calls():
    model = ROOT / "models" / "m2_3dof_xy_identity" / "model.safetensors"
    # The original reproducer ran 27 s before the interrupt landed.
    call = f"osmc.Coordinates.load({str(model)!r}).jacobians(np.zeros((2_000_000, 3)))"
    assert interrupted_after(call, delay=0.3) < 1.0


def test_ctrl_c_interrupts_simulate_and_finishes_its_log(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(SCENARIO.format(duration=5000.0))
    out = tmp_path / "s.mcap"
    lag = interrupted_after(f"osmc.simulate({str(sc)!r}, out={str(out)!r})", delay=1.0)
    assert lag < 1.0
    import json

    from mcap.reader import make_reader

    with out.open("rb") as f:
        status = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages() if c.topic == "/status"]
    assert status and status[0]["status"] == "interrupted"


def test_ctrl_c_interrupts_simulate_many_on_every_thread(tmp_path):
    """The sweep's workers stop too: the calling thread asks Python's signal handlers (only the
    main thread can) and tells the others; 4 runs of 5000 s on 2 threads would take minutes."""
    sc = tmp_path / "s.toml"
    sc.write_text(SCENARIO.format(duration=5000.0))
    lag = interrupted_after(f"osmc.simulate_many({str(sc)!r}, samples=4, spread=0.05, jobs=2)", delay=1.0)
    assert lag < 1.0


def test_an_allocation_that_cannot_fit_is_a_memory_error():
    res = run_python("""
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (4 << 30, 4 << 30))
        import osmc
        try:
            osmc.PlanarChain([1.0, 1.0, 1.0]).sample_configurations(10**9, threshold=0.0)
        except MemoryError as e:
            print("MemoryError", e)
    """)
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("MemoryError") and "bytes" in res.stdout, res.stdout


def test_a_urdf_nested_20000_deep_is_an_error_not_a_segfault(tmp_path):
    p = tmp_path / "deep.urdf"
    p.write_text('<robot name="r">' + "<a>" * 20000 + "</a>" * 20000 + "</robot>")
    res = run_python(f"""
        import osmc
        try:
            osmc.PlanarChain.from_urdf({str(p)!r})
        except osmc.OsmcFileError as e:
            print("refused:", e)
    """)
    assert res.returncode == 0, res.stderr
    assert "nested more than" in res.stdout


def test_overflowing_forward_dynamics_is_refused():
    arm = osmc.PlanarChain([1.0, 1.0, 1.0])
    with pytest.raises(osmc.OsmcValueError, match="not finite"):
        arm.forward_dynamics([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e308, 1e308, 0.0])


def test_an_unstable_prefilter_step_is_refused():
    f = osmc.Prefilter([0.0])
    with pytest.raises(osmc.OsmcValueError, match="use dt <="):
        f.step([1.0], 0.5)
    f.step([1.0], 0.01)


def test_a_task_with_white_space_is_refused():
    with pytest.raises(osmc.OsmcValueError, match="white space"):
        osmc.PlanarChain([1.0, 1.0]).jacobian([0.0, 0.0], " x")


def test_simulate_refuses_a_fifo_or_device_as_out(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(SCENARIO.format(duration=0.05))
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(osmc.OsmcValueError, match="FIFO"):
        osmc.simulate(sc, out=fifo)
    assert not fifo.is_file()
    if os.geteuid() != 0:
        print("SKIPPED the device-node case: not root, cannot mknod")
        return
    null = tmp_path / "null"
    try:
        os.mknod(null, 0o666 | 0o020000, os.makedev(1, 3))
    except OSError as e:
        print(f"SKIPPED the device-node case: mknod failed ({e})")
        return
    with pytest.raises(osmc.OsmcValueError, match="character device"):
        osmc.simulate(sc, out=null)
    assert not null.is_file()


def test_simulate_refuses_runs_that_would_keep_too_many_samples(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(SCENARIO.format(duration=50000.0))
    with pytest.raises(osmc.OsmcValueError, match="MAX_KEPT_SAMPLES"):
        osmc.simulate(sc)


def test_simulate_on_a_fifo_says_it_is_not_a_regular_file(tmp_path):
    fifo = tmp_path / "f.toml"
    os.mkfifo(fifo)
    with pytest.raises(osmc.OsmcFileError, match=r"not a regular file \(a FIFO\)"):
        osmc.simulate(str(fifo))


def test_simulate_never_replaces_its_model(tmp_path):
    model = tmp_path / "m.safetensors"
    model.write_bytes((ROOT / "models/m5_3dof_x_inverse_mass/model.safetensors").read_bytes())
    before = model.read_bytes()
    sc = ROOT / "scenarios/b_interleaved_3dof_zeta07.toml"
    with pytest.raises(osmc.OsmcError, match="an input of this run"):
        osmc.simulate(str(sc), model=str(model), out=str(model), duration=0.05)
    assert model.read_bytes() == before


def test_a_negative_joint_index_is_a_value_error_naming_joints():
    arm = osmc.PlanarChain([1.0, 1.0, 1.0])
    with pytest.raises(osmc.OsmcValueError, match=r"joints\[0\] = -1 is invalid: not a joint number in 1..=3"):
        osmc.Coordinates.analytic("joint_subset", arm, joints=[-1, 2])


def test_a_prefilter_with_zeta_0_is_refused_as_in_scenarios():
    with pytest.raises(osmc.OsmcValueError, match="zeta"):
        osmc.Prefilter([0.0], zeta=0.0)


def test_overflowing_results_name_the_argument():
    arm = osmc.PlanarChain([1.0, 1.0, 1.0])
    q = [0.3, 0.2, 0.1]
    with pytest.raises(osmc.OsmcValueError, match="qd"):
        arm.kinetic_energy(q, [1e300, 0.0, 0.0])
    with pytest.raises(osmc.OsmcValueError, match="qdd"):
        arm.inverse_dynamics(q, [0.0] * 3, [1e308] * 3)
    coords = osmc.Coordinates.load(str(ROOT / "models/m5_3dof_x_inverse_mass/model.safetensors"))
    assert all(abs(v) < 1e6 for v in coords.jacobian_dot_times(q, [1.0, 0.0, 0.0]))
    with pytest.raises(osmc.OsmcValueError, match="qd"):
        coords.jacobian_dot_times(q, [1e300, 0.0, 0.0])


def test_plot_refuses_an_output_that_is_its_input_or_not_a_png(tmp_path):
    log = tmp_path / "run.mcap"
    log.write_bytes(b"not read")
    for out, what in [(str(log), "must end in .png"), (str(tmp_path / "x.mcap"), "must end in .png")]:
        r = subprocess.run([sys.executable, "-m", "osmc.plot", str(log), "-o", out],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2, r.stderr
        assert what in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert log.read_bytes() == b"not read"
