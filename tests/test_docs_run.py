"""Every code block of the docs runs: README.md, docs/*.md, trainer/README.md and the Python
package's README. A block runs as a reader would run it, from the repository root, except that
what it writes goes to a scratch directory (the commands run in a directory whose entries link to
the repository's, so relative paths resolve and outputs stay out of the checkout):

- ``python``: the block as a script;
- ``sh`` / ``bash``: each command line, the CLI names mapped to the builds the suite has
  (``cargo run --release -p osmc-sim --``, ``./target/release/osmc``, ``osmc`` → the osmc
  binary; ``python``, ``.venv/bin/python`` → this interpreter), ``--out`` into the scratch
  directory, and long jobs at the smallest size that still runs them (``SMALLER``);
- ``toml``: a whole scenario is simulated for a few steps; a fragment (no ``name``) replaces
  the tables of the shipped scenario named in ``FRAGMENT_BASES``;
- ``json``: parsed (a fragment ``"key": {...}`` as the object it belongs in);
- ``rust``: the file is compiled and run as a doctest of osmc-core (``cargo test --doc``);
  a ``rust ignore`` block sketches real code and every item it declares must exist in the crates;
- ``text`` and unlabelled blocks are diagrams, formulas and outputs, not code.

A command the suite itself is (the test script, the set-up, packaging) is not run inside the
suite: ``RUN_BY_THE_SUITE`` names, for each, where the suite runs it, and that place is checked.
"""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from osmc_paths import ROOT, osmc_binary

DOC_FILES = sorted({ROOT / "README.md", ROOT / "trainer" / "README.md", ROOT / "crates" / "osmc-py" / "README.md",
                    *(ROOT / "docs").glob("*.md")})

#: Commands the suite is made of: where the suite runs each (a file and a text it contains).
RUN_BY_THE_SUITE = {
    "bash scripts/test.sh": (".ci/run", "bash scripts/test.sh"),
    "bash scripts/setup.sh": ("scripts/test.sh", "bash scripts/setup.sh"),
    ".venv/bin/python -m pytest trainer/tests -q": ("scripts/test.sh", "pytest_suite trainer/tests"),
    "OSMC_WHEEL=/tmp/wheels-py python -m pytest -q crates/osmc-py/tests": (
        "scripts/test.sh", "pytest_suite crates/osmc-py/tests"),
    "pip install maturin": ("scripts/requirements.txt", "maturin"),
    "maturin build --release -m crates/osmc-py/Cargo.toml -o target/wheels": (
        "crates/osmc-py/tests/test_py_packaging.py", "def test_wheel_installs_into_fresh_venv"),
    "pip install target/wheels/osmc-*.whl": (
        "crates/osmc-py/tests/test_py_packaging.py", "def test_wheel_installs_into_fresh_venv"),
    "maturin build --release -m crates/osmc-py/Cargo.toml -o /tmp/wheels-py": (
        "crates/osmc-py/tests/test_py_packaging.py", "def test_wheel_installs_into_fresh_venv"),
    "pip install --force-reinstall --no-deps /tmp/wheels-py/osmc-*.whl": (
        "crates/osmc-py/tests/test_py_packaging.py", "def test_wheel_installs_into_fresh_venv"),
    "make reproduce": ("tests/test_reproduce.py", "def test_fast_report_on_tiny_inputs"),
}

#: Arguments appended to a long command (argparse and clap take the last value of an option):
#: the same command at the smallest size that still runs every part of it.
SMALLER = {
    "osmc_trainer train": ["--set", "epochs=1", "--set", "steps_per_epoch=2", "--set", "samples_per_epoch=64",
                           "--set", "val_samples=64", "--set", "eval_samples=200", "--set", "threads=1"],
    "osmc_trainer evaluate": ["--samples", "200", "--no-figures"],
    "osmc_trainer front": ["--set", "epochs=1", "--set", "steps_per_epoch=2", "--set", "samples_per_epoch=64",
                           "--set", "val_samples=64", "--set", "eval_samples=200", "--set", "threads=1", "--no-timing"],
    "osmc.nullspace_benchmark": ["--starts", "1", "--experiments", "swing", "--quiet",
                                 "--controllers", "DC projector, swivel angle"],
    "osmc demo": ["--duration", "0.5"],
    "osmc run": ["--duration", "0.5"],
    "osmc simulate": ["--duration", "0.5"],
}

#: A TOML fragment (no `name`) of a doc, and the shipped scenario whose tables it replaces.
FRAGMENT_BASES = {"docs/logs.md": "scenarios/g_panda_nullspace_elbow.toml"}

#: Seconds any one block may take.
BLOCK_TIMEOUT_S = 240


@dataclass
class Block:
    file: Path
    line: int
    info: str
    text: str

    @property
    def lang(self) -> str:
        return re.split(r"[ ,]", self.info)[0]

    @property
    def id(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def blocks() -> list[Block]:
    out = []
    for f in DOC_FILES:
        lines = f.read_text().splitlines()
        i = 0
        while i < len(lines):
            m = re.match(r"^```(.*)$", lines[i])
            if m:
                j = i + 1
                while j < len(lines) and lines[j] != "```":
                    j += 1
                assert j < len(lines), f"{f}:{i + 1}: unterminated code block"
                out.append(Block(f, i + 1, m.group(1).strip(), "\n".join(lines[i + 1:j]) + "\n"))
                i = j
            i += 1
    return out


BLOCKS = blocks()


def of(*langs: str) -> list[Block]:
    return [b for b in BLOCKS if b.lang in langs]


def test_every_block_has_a_known_language():
    known = {"python", "sh", "bash", "toml", "json", "rust", "text", ""}
    unknown = [(b.id, b.info) for b in BLOCKS if b.lang not in known]
    assert not unknown, f"code blocks in a language this test cannot run: {unknown}"
    # The test ran something: the README's own blocks are among them.
    assert any(b.file.name == "README.md" and b.lang == "python" for b in BLOCKS)


@pytest.fixture
def work(tmp_path: Path) -> Path:
    """A directory whose entries link to the repository's: relative paths of the docs resolve,
    and a new file lands here, never in the checkout."""
    w = tmp_path / "work"
    w.mkdir()
    for entry in ROOT.iterdir():
        if entry.name != ".git":
            (w / entry.name).symlink_to(entry)
    (w / "out").mkdir()
    return w


def run(cmd: list[str], cwd: Path, what: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONUNBUFFERED="1")
    r = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=BLOCK_TIMEOUT_S, env=env)
    assert r.returncode == 0, f"{what}: {shlex.join(cmd)} exited {r.returncode}\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    return r


@pytest.mark.parametrize("block", of("python"), ids=lambda b: b.id)
def test_python_blocks_run(block: Block, work: Path):
    script = work / "out" / "block.py"
    script.write_text(block.text)
    run([sys.executable, str(script)], work, block.id)


def commands(block: Block) -> list[str]:
    """The command lines of a shell block (comments dropped; a trailing backslash continues)."""
    out, cur = [], ""
    for line in block.text.splitlines():
        line = re.sub(r"\s+#.*$", "", line).strip()
        if not line or line.startswith("#"):
            continue
        if line.endswith("\\"):
            cur += line[:-1] + " "
            continue
        out.append(cur + line)
        cur = ""
    return out


def mapped(command: str, work: Path) -> list[str]:
    """The argv that runs `command` here (module docstring)."""
    argv = shlex.split(command)
    if argv[:2] == ["bash", "scripts/demo.sh"]:
        # demo.sh sets up, builds the release CLI and runs `osmc demo "$@"`: the demo is that run.
        assert 'osmc demo "$@"' in (ROOT / "scripts" / "demo.sh").read_text()
        argv = ["osmc", "demo", *argv[2:]]
    for prefix in (["cargo", "run", "--release", "-p", "osmc-sim", "--"], ["./target/release/osmc"]):
        if argv[:len(prefix)] == prefix:
            argv = ["osmc", *argv[len(prefix):]]
    if argv[0] in ("python", ".venv/bin/python", "python3"):
        argv = [sys.executable, *argv[1:]]
        name = " ".join(argv[2:4]) if argv[1:2] == ["-m"] else argv[1]
    elif argv[0] == "osmc":
        argv = [str(osmc_binary()), *argv[1:]]
        name = " ".join(["osmc", *argv[1:2]])
    elif argv[:2] == ["cargo", "run"] and "--example" in argv and "--" in argv:
        # `cargo test` built the example (target/debug/examples/); run that build, as cargo would.
        example = argv[argv.index("--example") + 1]
        target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
        built = target / "debug" / "examples" / example
        rest = argv[argv.index("--") + 1:]
        argv = [str(built), *rest] if built.is_file() else ["cargo", "run", "--quiet", *argv[2:]]
        name = "cargo run"
    else:
        raise AssertionError(f"no rule runs {command!r}: add one to this test, or run it in the suite "
                             f"and name where in RUN_BY_THE_SUITE")
    for key, extra in SMALLER.items():
        if name == key or name.startswith(key + " "):
            argv += extra
    # Outputs go to the scratch directory; never a file of the checkout or an absolute path.
    for i, a in enumerate(argv[:-1]):
        if a in ("--out", "-o"):
            argv[i + 1] = str(work / "out" / Path(argv[i + 1]).name)
    return argv


def shell_commands() -> list[tuple[Block, str]]:
    return [(b, c) for b in of("sh", "bash") for c in commands(b)]


@pytest.mark.parametrize("block,command", shell_commands(), ids=lambda v: v.id if isinstance(v, Block) else None)
def test_shell_commands_run(block: Block, command: str, work: Path):
    if command in RUN_BY_THE_SUITE:
        file, text = RUN_BY_THE_SUITE[command]
        assert text in (ROOT / file).read_text(), f"{block.id}: {command!r} is said to run in {file}, which lacks {text!r}"
        return
    run(mapped(command, work), work, block.id)


def test_the_suite_runs_every_command_it_does_not_run_here():
    said = {c for _, c in shell_commands()}
    stale = sorted(set(RUN_BY_THE_SUITE) - said)
    assert not stale, f"RUN_BY_THE_SUITE names commands no doc has any more: {stale}"


@pytest.mark.parametrize("block", of("toml"), ids=lambda b: b.id)
def test_toml_blocks_are_scenarios_that_run(block: Block, work: Path):
    text = block.text
    if not re.search(r"^name\s*=", text, re.M):
        base = FRAGMENT_BASES[str(block.file.relative_to(ROOT))]
        tables = set(re.findall(r"^\[([a-z_]+)\]", text, re.M))
        kept, skip = [], False
        for line in (ROOT / base).read_text().splitlines():
            m = re.match(r"^\[\[?([a-z_]+)\]\]?", line)
            if m:
                skip = m.group(1) in tables
            if not skip:
                kept.append(line)
        text = "\n".join(kept) + "\n" + text
    # The block's paths are relative to scenarios/ (a scenario's paths resolve from its file).
    scenario = work / "scenarios_from_docs" / "block.toml"
    scenario.parent.mkdir()
    (work / "scenarios_from_docs" / "models").symlink_to(ROOT / "models")
    scenario.write_text(text.replace('"../models/', '"models/'))
    run([str(osmc_binary()), "simulate", str(scenario), "--duration", "0.01", "--no-log"], work, block.id)


@pytest.mark.parametrize("block", of("json"), ids=lambda b: b.id)
def test_json_blocks_parse(block: Block):
    text = block.text.strip()
    doc = json.loads(text if text.startswith("{") else "{" + text + "}")
    assert isinstance(doc, dict) and doc


def test_rust_blocks_are_doctests_or_sketches_of_real_code():
    doctested = {"README.md": ROOT / "crates" / "osmc-core" / "src" / "lib.rs"}
    sources = "\n".join(p.read_text() for p in (ROOT / "crates").rglob("*.rs"))
    for b in of("rust"):
        rel = str(b.file.relative_to(ROOT))
        if "ignore" not in re.split(r"[ ,]", b.info):
            lib = doctested.get(rel)
            assert lib is not None and f'include_str!("../../../{rel}")' in lib.read_text(), \
                f"{b.id}: a rust block of a file no crate runs as a doctest (mark a sketch `rust ignore`)"
            continue
        decls = re.findall(r"\b(?:fn|struct|const|macro_rules!|trait)\s+([A-Za-z_][A-Za-z0-9_]*)", b.text)
        impls = re.findall(r"\bimpl\s+([A-Za-z_]+)\s+for\s+([A-Za-z_]+)", b.text)
        assert decls or impls, f"{b.id}: a sketch that declares nothing"
        missing = [d for d in decls if not re.search(rf"\b(?:fn|struct|const|macro_rules!|trait)\s+{d}\b", sources)]
        missing += [f"impl {a} for {t}" for a, t in impls
                    if not re.search(rf"\bimpl(?:<[^>]*>)?\s+{a}(?:<[^>]*>)?\s+for\s+{t}\b", sources)]
        assert not missing, f"{b.id}: the sketch names items the crates do not have: {missing}"
