"""The stubs match the compiled module, and the built wheel installs into a fresh venv."""

from __future__ import annotations

import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

import osmc


def test_stubtest_passes():
    """`python -m mypy.stubtest osmc._osmc`: every runtime name has a matching stub."""
    result = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "osmc._osmc"],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_package_is_typed():
    pkg = Path(osmc.__file__).parent
    assert (pkg / "py.typed").exists() and (pkg / "_osmc.pyi").exists()


def test_docstrings_have_examples():
    for name in ["forward_kinematics", "jacobian", "jacobians", "sample_configurations", "mass_matrix"]:
        assert ">>>" in getattr(osmc.PlanarChain, name).__doc__, name
    assert ">>>" in osmc.__doc__


def test_wheel_installs_into_fresh_venv(tmp_path):
    """OSMC_WHEEL must point at the built wheel (the README's test command sets it)."""
    wheel = os.environ.get("OSMC_WHEEL")
    assert wheel, "set OSMC_WHEEL to the path of the built osmc wheel (see crates/osmc-py/README.md)"
    wheel_path = Path(wheel)
    if wheel_path.is_dir():
        wheels = sorted(wheel_path.glob("osmc-*.whl"), key=lambda p: p.stat().st_mtime)
        assert wheels, f"no osmc wheel in {wheel_path}"
        wheel_path = wheels[-1]
    assert wheel_path.is_file(), wheel_path
    env_dir = tmp_path / "venv"
    # No pip of its own (bootstrapping one takes seconds): this environment's pip installs into it.
    venv.EnvBuilder(with_pip=False, system_site_packages=False).create(env_dir)
    py = env_dir / "bin" / "python"
    # numpy from the already-installed environment's wheels cache is not guaranteed; let pip
    # resolve it (PyPI is reachable), but never reinstall osmc from anywhere but the wheel.
    pip = subprocess.run(
        [sys.executable, "-m", "pip", "--python", str(py), "install", "--quiet", "--disable-pip-version-check",
         str(wheel_path)],
        capture_output=True,
        text=True,
    )
    assert pip.returncode == 0, pip.stdout + pip.stderr
    code = (
        "import osmc, numpy as np; a = osmc.PlanarChain([0.5, 0.5]); "
        "assert a.forward_kinematics([0, 0]).tolist() == [1.0, 0.0, 0.0]; "
        "assert a.sample_configurations(10).shape == (10, 2); "
        "import pathlib; p = pathlib.Path(osmc.__file__).parent; "
        "assert (p / 'py.typed').exists() and (p / '_osmc.pyi').exists(); print(osmc.__version__)"
    )
    run = subprocess.run([str(py), "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.strip() == osmc.__version__


@pytest.mark.parametrize("mod", ["osmc._osmc"])
def test_compiled_module_is_private(mod):
    import importlib

    m = importlib.import_module(mod)
    assert m.PlanarChain is osmc.PlanarChain


def test_docstring_examples_run():
    """The >>> examples in the docstrings (those not marked +SKIP) run and print what they show."""
    import doctest

    import numpy as np

    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    globs = {"osmc": osmc, "np": np}
    tests = finder.find(osmc, "osmc", globs=globs)
    for cls in [osmc.PlanarChain, osmc.Coordinates, osmc.AugmentedImpedance]:
        tests += finder.find(cls, cls.__name__, globs=globs)
    ran = 0
    for t in tests:
        if t.examples:
            runner.run(t)
            ran += len(t.examples)
    assert ran >= 10
    assert runner.failures == 0, f"{runner.failures} docstring example(s) failed (see the output above)"


def test_batched_calls_release_the_gil():
    """While a long batched call runs in a thread, the main thread keeps executing Python:
    main-thread ticks are seen strictly inside the call's time window."""
    import threading
    import time

    import numpy as np

    arm = osmc.PlanarChain([0.1] * 16)
    Q = np.random.default_rng(0).uniform(-1, 1, (400_000, 16))
    window: list[float] = []

    def work():
        window.append(time.perf_counter())
        arm.mass_matrices(Q)
        window.append(time.perf_counter())

    worker = threading.Thread(target=work)
    ticks: list[float] = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        time.sleep(0)
    worker.join()
    start, end = window
    margin = 0.2 * (end - start)
    inside = [t for t in ticks if start + margin < t < end - margin]
    # With the GIL held during the call, the main thread could not tick inside the window.
    assert end - start > 0.01 and len(inside) > 10, (end - start, len(inside))
