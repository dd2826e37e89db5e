"""The report generator (scripts/reproduce.py) in its fast mode on a tiny scenario set.

Runs the generator end to end — the shipped models' evaluations, a dynamic scenario, the passive
pendulum, and a scenario whose model file does not exist — and checks that it writes REPORT.md with every
section, real numbers for the run that works, a readable figure, and a "not available" row naming
the missing file instead of a traceback. Needs the `osmc` binary (cargo builds target/debug/osmc
for its own tests; target/release/osmc or $OSMC_BIN are preferred).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

from osmc_paths import osmc_binary

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "scripts" / "reproduce.py"
SECTIONS = ("Training", "Compact coordinates",
            "Kinematic decoupling", "Dynamic decoupling", "Feed-forward", "null-space projection", "Square tracing", "Performance",
            "Thesis figures of chapters 5 and 6")
#: Figures of scripts/report/figures.py: each has a row and a caption carrying its thesis number.
THESIS_FIGURES = ("Fig. 5.4", "Fig. 6.3(b)", "Fig. 6.5", "Fig. 6.6", "Fig. 6.7", "Fig. A.4", "Table 6.2", "Fig. 6.12", "Fig. A.7")
#: A hang guard only: the run takes ~10 s of CPU, but the shared 2-core VM is often loaded 6-fold.
TIMEOUT_S = 300


def test_fast_report_on_tiny_inputs(tmp_path: Path) -> None:
    scen = tmp_path / "scenarios"
    scen.mkdir()
    # Cheap stand-ins keep the test fast also with an unoptimised binary: the schedule of (b) with the
    # analytic xi = (q2, q3) plays the zeta = 0.7 run (the generator only reads its name and metrics).
    for src, name in (("e_naive_joint_subset_3dof", "b_interleaved_3dof_zeta07"), ("p_passive_3dof", "p_passive_3dof")):
        text = (ROOT / "scenarios" / f"{src}.toml").read_text()
        # Paths inside a scenario are relative to its file: point them back at the repository.
        text = text.replace('"../', f'"{ROOT}/')
        text = re.sub(r'(?m)^name = ".*"', f'name = "{name}"', text, count=1)
        (scen / f"{name}.toml").write_text(text)
    broken = (ROOT / "scenarios" / "b_interleaved_3dof_zeta07.toml").read_text().replace('"../', f'"{ROOT}/')
    broken = broken.replace("m5_3dof_x_inverse_mass/model.safetensors", "m9_missing/model.safetensors")
    broken = re.sub(r'(?m)^name = ".*"', 'name = "b_interleaved_3dof_zeta03"', broken, count=1)
    (scen / "b_interleaved_3dof_zeta03.toml").write_text(broken)
    out = tmp_path / "docs"
    p = subprocess.run(
        [sys.executable, str(SCRIPT), "--fast", "--speed-steps", "0", "--osmc", str(osmc_binary()),
         "--scenarios", str(scen), "--out", str(out), "--work", str(tmp_path / "work")],
        capture_output=True, text=True, timeout=TIMEOUT_S, cwd=ROOT,
    )
    assert p.returncode == 0, p.stdout + p.stderr
    assert "Traceback" not in p.stdout + p.stderr
    assert f"report at {out / 'REPORT.md'}" in p.stdout
    report = (out / "REPORT.md").read_text()
    for s in SECTIONS:
        assert re.search(rf"(?m)^## .*{re.escape(s)}", report), f"section {s!r} missing"
    # The missing model is a row naming the file, not a crash.
    assert re.search(r"ζ = 0\.3 \| — \| not available: .*m9_missing", report), report
    # The run that works has numbers: the peak coupling of its xi-only phases, (the first ξ jump is at 4 s).
    row = next(ln for ln in report.splitlines() if ln.startswith("| peak ‖x − x_set‖ during ξ₁ jumps"))
    assert re.search(r"ζ=0\.7: ([0-9.]+|[0-9.]+·10\^-?\d+) m", row), row
    # The energy row of the passive run carries a finite number.
    assert re.search(r"max abs\(E − E\(0\)\) over the run \| .* \| [0-9.·^\-]+ J", report), report
    # The thesis figures of report/figures.py: a row and a captioned figure each, no failed part.
    for label in THESIS_FIGURES:
        assert re.search(rf"(?m)^\| {re.escape(label)}", report), f"no row for {label}"
        assert re.search(rf"(?m)^\*{re.escape(label)}", report), f"no figure caption for {label}"
    assert not re.search(r"(?m)^\| (Fig\.|Table) [0-9A.]+[^|]*\| — \| not available: \w+Error", report), "a thesis-figure part raised"
    # Figures exist, are PNGs, and are embedded.
    figs = sorted((out / "report").glob("*.png"))
    assert any(f.name == "dynamic_x_xi1.png" for f in figs), figs
    for f in figs:
        assert f.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"report/{f.name}" in report
    # Performance: the mass-matrix ratio against Pinocchio is measured (a finite speed-up).
    assert re.search(r"Pinocchio .* `crba` per call from Python \| [0-9.]+ µs \| [0-9.]+×", report), report
