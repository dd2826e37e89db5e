"""The files a user looks for before using or citing the project: the licences the metadata
names, a changelog and a citation file at the version the crates carry, and package metadata
that describes what the package does (no placeholder)."""

from __future__ import annotations

import importlib.metadata
import re
import tomllib
from pathlib import Path

import osmc

ROOT = Path(__file__).resolve().parents[1]
#: The metadata files of the project's packages.
MANIFESTS = ["Cargo.toml", "crates/osmc-core/Cargo.toml", "crates/osmc-sim/Cargo.toml", "crates/osmc-franka/Cargo.toml",
             "crates/osmc-py/Cargo.toml", "crates/osmc-py/pyproject.toml", "trainer/pyproject.toml"]


def workspace() -> dict:
    return tomllib.loads((ROOT / "Cargo.toml").read_text())["workspace"]["package"]


def test_the_licences_the_metadata_names_are_shipped():
    spdx = workspace()["license"]
    assert spdx == "MIT OR Apache-2.0"
    assert "MIT License" in (ROOT / "LICENSE-MIT").read_text()
    assert "Apache License" in (ROOT / "LICENSE-APACHE").read_text()
    assert "Version 2.0" in (ROOT / "LICENSE-APACHE").read_text()
    trainer = tomllib.loads((ROOT / "trainer/pyproject.toml").read_text())["project"]
    assert trainer["license"] == spdx
    bindings = tomllib.loads((ROOT / "crates/osmc-py/pyproject.toml").read_text())["project"]
    assert bindings["license"]["text"] == spdx


def test_changelog_and_citation_carry_the_crates_version():
    version = workspace()["version"]
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog
    assert f"## [{version}]" in changelog
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M)
    assert re.search(rf"^version: {re.escape(version)}$", cff, re.M)
    assert "Orthogonal Manifold Foliations for Impedance Control" in cff
    trainer = tomllib.loads((ROOT / "trainer/pyproject.toml").read_text())["project"]
    assert trainer["version"] == version
    assert osmc.__version__ == version


def test_metadata_describes_every_robot_and_has_no_placeholder():
    for rel in MANIFESTS:
        text = (ROOT / rel).read_text()
        for placeholder in ("example.invalid", "example.com", "TODO", "FIXME"):
            assert placeholder not in text, f"{rel}: placeholder {placeholder!r}"
    summary = importlib.metadata.metadata("osmc")["Summary"]
    assert "planar arms" not in summary and "robot arms" in summary, summary
    assert "planar arms" not in osmc.__doc__.splitlines()[0]
    core = tomllib.loads((ROOT / "crates/osmc-core/Cargo.toml").read_text())["package"]
    assert "spatial" in core["description"]
