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
    for name in ["fk", "jacobian", "jacobians", "sample_configurations", "mass_matrix"]:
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
    venv.EnvBuilder(with_pip=True, system_site_packages=False).create(env_dir)
    py = env_dir / "bin" / "python"
    # numpy from the already-installed environment's wheels cache is not guaranteed; let pip
    # resolve it (PyPI is reachable), but never reinstall osmc from anywhere but the wheel.
    pip = subprocess.run(
        [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(wheel_path)],
        capture_output=True,
        text=True,
    )
    assert pip.returncode == 0, pip.stdout + pip.stderr
    code = (
        "import osmc, numpy as np; a = osmc.PlanarChain([0.5, 0.5]); "
        "assert a.fk([0, 0]).tolist() == [1.0, 0.0, 0.0]; "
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
