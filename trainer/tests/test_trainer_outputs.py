"""What the trainer may write and replace (docs/logs.md, "The trainer's outputs"): --out never
replaces an input of the run nor anything but a previous training output (without --force); a
config name is a plain name; evaluate only reads the model and writes where --out says, never
replacing a larger evaluation without --force; files get the umask's mode; SIGTERM and SIGHUP
end a run like Ctrl-C; clear messages for malformed values."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from osmc_trainer.config import ConfigError, TrainConfig

from conftest import run_cli

ROOT = Path(__file__).resolve().parents[2]
MANIFEST = "manifest.json"  # outdir.MANIFEST, the mark of a training output
M1 = ROOT / "trainer" / "configs" / "m1_2dof_x_identity.toml"
TINY = ["--set", "epochs=1", "--set", "steps_per_epoch=2", "--set", "samples_per_epoch=50", "--set", "val_samples=20",
        "--set", "threads=1", "--set", "compile=off", "--quiet"]

CONFIG = """
name = "outs"
urdf = "models/urdf/planar2.urdf"
task = "x"
metric = "identity"
hidden = [8, 4]
epochs = {epochs}
steps_per_epoch = 2
samples_per_epoch = 50
val_samples = 20
eval_samples = 50
threads = 1
compile = "off"
"""
# The config files are written outside the repository: their URDF path is absolute (a relative
# path in a config resolves against the config file).
CONFIG = CONFIG.replace('"models/urdf/', f'"{ROOT}/models/urdf/')


def _env(umask: int | None = None) -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT / "trainer" / "src"))


def _config(d: Path, epochs: int = 1, name: str = "c.toml") -> Path:
    d.mkdir(parents=True, exist_ok=True)
    p = d / name
    p.write_text(CONFIG.format(epochs=epochs))
    return p


def _digest(d: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(d.iterdir())}


# ---------------------------------------------------------------------------------------------- --out


def test_out_holding_other_files_is_refused_and_left_alone(tmp_path):
    u = tmp_path / "u"
    u.mkdir()
    (u / "precious.txt").write_text("keep\n")
    res = run_cli("train", M1, *TINY, "--no-eval", "--out", u)
    assert res.returncode == 2, res.stderr
    assert str(u) in res.stderr and "precious.txt" in res.stderr and "--force" in res.stderr
    assert (u / "precious.txt").read_text() == "keep\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["u"]  # no staging folder, nothing renamed aside


def test_force_replaces_a_folder_that_is_not_an_output(tmp_path):
    u = tmp_path / "u"
    u.mkdir()
    (u / "precious.txt").write_text("keep\n")
    res = run_cli("train", _config(tmp_path / "cfg"), "--no-eval", "--quiet", "--force", "--out", u)
    assert res.returncode == 0, res.stderr
    assert not (u / "precious.txt").exists()
    manifest = json.loads((u / MANIFEST).read_text())
    assert manifest["written_by"] == "osmc_trainer train"
    assert set(manifest["files"]) == {p.name for p in u.iterdir()} == {"config.toml", "log.csv", "loss.png", "model.safetensors", MANIFEST}


@pytest.mark.parametrize("where", ["config_dir", "ancestor", "urdf_dir"])
def test_out_never_replaces_an_input_even_with_force(tmp_path, where):
    cfgdir = tmp_path / "cfg"
    cfg = _config(cfgdir)
    if where == "urdf_dir":
        urdf_dir = tmp_path / "robots"
        urdf_dir.mkdir()
        shutil.copy(ROOT / "models" / "urdf" / "planar2.urdf", urdf_dir / "r.urdf")
        cfg.write_text(CONFIG.format(epochs=1).replace(f"{ROOT}/models/urdf/planar2.urdf", str(urdf_dir / "r.urdf")))
        out = urdf_dir
    else:
        out = cfgdir if where == "config_dir" else tmp_path
    before = {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()}
    res = run_cli("train", cfg, "--no-eval", "--quiet", "--force", "--out", out)
    assert res.returncode == 2, res.stderr
    assert "an input of this run" in res.stderr and str(out) in res.stderr
    assert {p: p.read_bytes() for p in tmp_path.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("name", ["/tmp/abs_model", "../up", "a/b", ".hidden", "", "a\\b"])
def test_a_config_name_must_be_a_plain_name(tmp_path, name):
    with pytest.raises(ConfigError, match="'name' must be a plain name"):
        TrainConfig.load(_config(tmp_path), [f"name={json.dumps(name)}"])
    res = run_cli("train", _config(tmp_path), "--set", f"name={json.dumps(name)}", "--quiet")  # no --out: out/<name>
    assert res.returncode == 2 and "'name'" in res.stderr, res.stderr


def test_previous_outputs_are_recognised_exactly(tmp_path):
    from osmc_trainer.outdir import check_target, output_problem

    # an output of today's trainer: the manifest and only the names the trainer writes
    good = tmp_path / "good"
    good.mkdir()
    for n in ("config.toml", "log.csv", "model.safetensors"):
        (good / n).write_text("x")
    (good / MANIFEST).write_text(json.dumps({"written_by": "osmc_trainer train", "files": []}))
    assert output_problem(good) is None
    check_target(good)
    (good / "notes.txt").write_text("mine")
    assert "notes.txt" in output_problem(good)
    (good / "notes.txt").unlink()
    (good / "sub").mkdir()
    assert "not a regular file" in output_problem(good)
    (good / "sub").rmdir()
    (good / MANIFEST).write_text(json.dumps({"written_by": "someone else"}))
    assert output_problem(good) is not None
    # an output from before the manifest (the shipped models): the names, and a model with a training record
    legacy = tmp_path / "m1"
    shutil.copytree(ROOT / "models" / "m1_2dof_x_identity", legacy)
    (legacy / MANIFEST).unlink(missing_ok=True)  # the shipped folders were since copied, which marks them
    assert output_problem(legacy) is None
    (legacy / "model.safetensors").write_text("not a model")
    assert output_problem(legacy) is not None
    # an empty folder holds nothing to lose
    (tmp_path / "empty").mkdir()
    check_target(tmp_path / "empty")


def test_an_incomplete_folder_that_is_not_ours_is_refused(tmp_path):
    inc = tmp_path / "o.incomplete"
    inc.mkdir()
    (inc / "thesis.tex").write_text("mine")
    res = run_cli("train", _config(tmp_path / "cfg"), "--no-eval", "--quiet", "--out", tmp_path / "o")
    assert res.returncode == 2, res.stderr
    assert "o.incomplete" in res.stderr and "thesis.tex" in res.stderr
    assert (inc / "thesis.tex").read_text() == "mine"


def test_a_previous_output_is_replaced_whole_and_modes_follow_the_umask(tmp_path):
    cfg = _config(tmp_path / "cfg")
    out = tmp_path / "o"
    res = run_cli("train", cfg, "--quiet", "--out", out, umask=0o027)
    assert res.returncode == 0, res.stderr
    assert "n_source" not in res.stdout and not [ln for ln in res.stdout.splitlines() if ln.startswith("{")], res.stdout
    assert {"evaluation.json", "angles.png", "isolines.png"} <= {p.name for p in out.iterdir()}
    assert out.stat().st_mode & 0o777 == 0o750
    for p in out.iterdir():
        assert p.stat().st_mode & 0o777 == 0o640, (p.name, oct(p.stat().st_mode))
    # the second run (no evaluation) replaces the first one's folder: its evaluation is gone
    res = run_cli("train", cfg, "--quiet", "--no-eval", "--out", out, umask=0o002)
    assert res.returncode == 0, res.stderr
    assert not (out / "evaluation.json").exists()
    for p in out.iterdir():
        assert p.stat().st_mode & 0o777 == 0o664, (p.name, oct(p.stat().st_mode))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cfg", "o"]  # nothing left beside it


# ------------------------------------------------------------------------------------------- evaluate


@pytest.fixture(scope="module")
def f64_model(tmp_path_factory):
    """A trained output with float64 weights and an evaluation on 50 samples."""
    d = tmp_path_factory.mktemp("f64")
    res = run_cli("train", _config(d / "cfg"), "--set", "export_dtype=float64", "--quiet", "--out", d / "m")
    assert res.returncode == 0, res.stderr
    return d / "m"


def test_evaluate_only_reads_the_model(f64_model, tmp_path):
    m = tmp_path / "m"
    shutil.copytree(f64_model, m)
    before = _digest(m)
    res = run_cli("evaluate", m, "--samples", 30)
    assert res.returncode == 0, res.stderr
    assert "median" in res.stdout
    assert _digest(m) == before  # the f64 model, its evaluation and figures: byte for byte as they were


def test_evaluate_out_never_replaces_a_larger_evaluation_without_force(f64_model, tmp_path):
    m = tmp_path / "m"
    shutil.copytree(f64_model, m)
    model_bytes = (m / "model.safetensors").read_bytes()
    ev = m / "evaluation.json"
    assert json.loads(ev.read_text())["samples"] == 50
    old = ev.read_text()
    res = run_cli("evaluate", m, "--samples", 20, "--out", ev)
    assert res.returncode == 2, res.stderr
    assert "50 samples" in res.stderr and str(ev) in res.stderr
    assert ev.read_text() == old
    res = run_cli("evaluate", m, "--samples", 20, "--out", ev, "--force", umask=0o027)
    assert res.returncode == 0, res.stderr
    assert json.loads(ev.read_text())["samples"] == 20
    assert ev.stat().st_mode & 0o777 == 0o640 and (m / "angles.png").stat().st_mode & 0o777 == 0o640
    assert (m / "model.safetensors").read_bytes() == model_bytes
    assert not [p for p in m.iterdir() if p.name.startswith(".")]  # no temporary left behind
    # more samples than before: no --force needed; another name: its own figures beside it
    assert run_cli("evaluate", m, "--samples", 25, "--out", ev, "--no-figures").returncode == 0
    res = run_cli("evaluate", m, "--samples", 20, "--out", tmp_path / "quick.json")
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "quick.angles.png").exists() and (tmp_path / "quick.isolines.png").exists()


def test_evaluate_out_refuses_the_model_itself_and_foreign_files(f64_model, tmp_path):
    m = tmp_path / "m"
    shutil.copytree(f64_model, m)
    before = _digest(m)
    res = run_cli("evaluate", m, "--samples", 20, "--out", m / "model.safetensors", "--force")
    assert res.returncode == 2 and "input" in res.stderr, res.stderr
    notes = tmp_path / "notes.json"
    notes.write_text('{"mine": 1}')
    res = run_cli("evaluate", m, "--samples", 20, "--out", notes, "--no-figures")
    assert res.returncode == 2 and "not an evaluation" in res.stderr, res.stderr
    assert notes.read_text() == '{"mine": 1}' and _digest(m) == before


@pytest.mark.parametrize("samples", ["0", "-5", "ten"])
def test_evaluate_refuses_a_sample_count_that_is_not_positive(tmp_path, samples):
    m = tmp_path / "m1"
    shutil.copytree(ROOT / "models" / "m1_2dof_x_identity", m)  # a copy: an evaluate that writes must not reach the repo
    before = _digest(m)
    res = run_cli("evaluate", m, "--samples", samples, "--no-figures")
    assert res.returncode == 2, res.stderr
    assert "--samples" in res.stderr
    assert _digest(m) == before


# -------------------------------------------------------------------------------------------- signals


def _start(cfg: Path, out: Path, preexec=None) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "osmc_trainer", "train", str(cfg), "--out", str(out), "--quiet"],
                            cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec)


def _wait_for_training(p: subprocess.Popen, parent: Path) -> None:
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:  # until training has written its first log rows
        staged = [d for d in parent.iterdir() if d.name.endswith(".partial") and (d / "log.csv").exists()]
        if staged and len((staged[0] / "log.csv").read_text().splitlines()) > 2:
            return
        if p.poll() is not None:
            pytest.fail(f"the trainer ended early: {p.communicate()}")
        time.sleep(0.05)
    p.kill()
    pytest.fail("training did not start")


@pytest.mark.parametrize("sig,code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)])
def test_sigterm_and_sighup_end_a_run_like_ctrl_c(tmp_path, sig, code):
    cfg = _config(tmp_path / "cfg", epochs=100000)
    out = tmp_path / "o"
    # The signal's default disposition in the child, whatever the suite inherited (under nohup
    # SIGHUP arrives ignored, and an inherited ignored SIGHUP stays ignored: the test below).
    p = _start(cfg, out, preexec=lambda: signal.signal(sig, signal.SIG_DFL))
    try:
        _wait_for_training(p, tmp_path)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.communicate()
    assert p.returncode == code, err
    assert "Traceback" not in err and f"interrupted ({sig.name})" in err and "o.incomplete" in err, err
    assert not out.exists()
    inc = tmp_path / "o.incomplete"
    assert sig.name in (inc / "INCOMPLETE.txt").read_text()
    assert (inc / "log.csv").exists()
    assert not [d for d in tmp_path.iterdir() if d.name.endswith(".partial")]


def test_an_inherited_ignored_sighup_stays_ignored(tmp_path):
    cfg = _config(tmp_path / "cfg", epochs=100000)
    p = _start(cfg, tmp_path / "o", preexec=lambda: signal.signal(signal.SIGHUP, signal.SIG_IGN))  # as under nohup
    _wait_for_training(p, tmp_path)
    p.send_signal(signal.SIGHUP)
    time.sleep(1.0)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err


def _importing_torch(pid: int) -> bool:
    try:
        return "torch" in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_during_start_up_ends_cleanly(tmp_path, sig, code):
    if not Path("/proc/self/maps").exists():
        pytest.skip("needs /proc to see the start-up")
    cfg = _config(tmp_path / "cfg")
    p = _start(cfg, tmp_path / "o")
    deadline = time.monotonic() + 60
    while not _importing_torch(p.pid) and p.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    p.send_signal(sig)  # torch's libraries are being loaded: the trainer has not started training
    _, err = p.communicate(timeout=60)
    assert p.returncode == code, err
    assert "Traceback" not in err and f"interrupted ({sig.name})" in err, err
    assert sorted(q.name for q in tmp_path.iterdir()) == ["cfg"]


# ------------------------------------------------------------------------------------------- messages


def test_a_list_element_of_the_wrong_type_is_named(tmp_path):
    with pytest.raises(ConfigError) as e:
        TrainConfig.load(_config(tmp_path), ["hidden=[8.5]"])
    msg = str(e.value)
    assert "'hidden'" in msg and "element 0" in msg and "float 8.5" in msg and "int" in msg
    assert "got list" not in msg


@pytest.mark.parametrize("override,key", [("epochs=[1,", "epochs"), ("lr=3e-4x", "lr"), ("hidden=[8,4", "hidden"),
                                          ("normalise=yes", "normalise"), ("lr_final=1e", "lr_final")])
def test_a_malformed_set_value_is_refused_for_a_key_that_is_not_a_string(tmp_path, override, key):
    with pytest.raises(ConfigError, match=f"not a valid TOML value for key '{key}'"):
        TrainConfig.load(_config(tmp_path), [override])
    res = run_cli("train", _config(tmp_path), "--set", override, "--quiet", "--out", tmp_path / "o")
    assert res.returncode == 2 and f"'{key}'" in res.stderr and "Traceback" not in res.stderr, res.stderr


def test_bare_words_still_set_string_keys(tmp_path):
    cfg = TrainConfig.load(_config(tmp_path), ["task=phi", "residual=l2", "tip=link2"])
    assert (cfg.task, cfg.residual, cfg.tip) == ("phi", "l2", "link2")
    with pytest.raises(ConfigError, match="several lines"):
        TrainConfig.load(_config(tmp_path), ["epochs=1\nlr = 5"])


def test_out_is_never_the_working_directory_or_the_root(tmp_path, monkeypatch):
    from osmc_trainer.outdir import check_target

    work = tmp_path / "w" / "sub"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    for out in (".", "..", str(tmp_path / "w"), str(work)):
        with pytest.raises(ConfigError, match="working directory"):
            check_target(Path(out), force=True)
    with pytest.raises(ConfigError, match="names no folder"):
        check_target(Path("/"), force=True)
    check_target(Path("../other"))  # a sibling is fine


def test_main_in_process_gives_the_callers_signal_handlers_back(tmp_path, capsys):
    from osmc_trainer.cli import main

    handled = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    before = {s: signal.getsignal(s) for s in handled}
    assert main(["train", str(tmp_path / "missing.toml")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert {s: signal.getsignal(s) for s in handled} == before


#: The headings of trainer/README.md's summary tables and the model folders each is printed from.
SUMMARY_TABLES = {
    "### All five shipped models (`python -m osmc_trainer summary models/m*`)":
        lambda: sorted((ROOT / "models").glob("m[1-5]_*")),
    "### The five thesis-sized models (`python -m osmc_trainer summary models/thesis/m* models/m3_3dof_x_identity`)":
        lambda: sorted([*(ROOT / "models" / "thesis").glob("m[1-5]_*"), ROOT / "models" / "m3_3dof_x_identity"], key=lambda p: p.name),
}


@pytest.mark.parametrize("heading", list(SUMMARY_TABLES))
def test_the_readme_table_of_the_shipped_models_is_what_summary_prints(heading):
    """trainer/README.md's summary tables — the shipped defaults and the thesis-sized networks — are the
    output of `python -m osmc_trainer summary` on those folders, row for row."""
    from osmc_trainer.cli import summary_table

    printed = summary_table(SUMMARY_TABLES[heading]()).splitlines()
    readme = (ROOT / "trainer" / "README.md").read_text()
    section = readme.split(heading, 1)[1]
    rows = [ln for ln in section.splitlines() if ln.startswith("|")]
    table = rows[:len(printed)]
    assert table == printed


def test_the_readme_figures_of_the_spatial_models_are_their_evaluations():
    """The rows of trainer/README.md's spatial-model table quote each shipped model's
    evaluation.json (`training` set): |angle − 90°| median / p95, thesis normalisation, ξ vs ξ."""
    import re

    readme = (ROOT / "trainer" / "README.md").read_text()
    checked = 0
    for name in ("panda_pose_inverse_mass", "panda_xyz_inverse_mass", "xarm7_pose_inverse_mass"):
        row = next(ln for ln in readme.splitlines() if ln.startswith(f"| {name}"))
        pairs = re.findall(r"([\d.]+) / ([\d.]+)", row)
        s = json.loads((ROOT / "models" / name / "evaluation.json").read_text())["sets"]["training"]
        stats = [s["task_vs_self_motion"], s["task_vs_self_motion_thesis"]]
        if "self_motion_vs_self_motion" in s:
            stats.append(s["self_motion_vs_self_motion"])
        assert len(pairs) == len(stats), (name, row)
        for (median, p95), st in zip(pairs, stats):
            for text, value in ((median, st["median_abs_dev_deg"]), (p95, st["p95_abs_dev_deg"])):
                decimals = len(text.split(".")[1]) if "." in text else 0
                assert float(text) == round(value, decimals), (name, text, value)
                checked += 1
    assert checked == 14
