"""Training loop (Algorithm 2) through osmc: a short run lowers the loss, runs are deterministic per seed,
the outputs are written, and the evaluation reports its statistics."""

import csv
import json
from pathlib import Path

import pytest
import torch

from osmc_trainer import train as train_module
from osmc_trainer.config import ConfigError, TrainConfig
from osmc_trainer.train import COMPILE_MIN_STEPS, compiles, train


def tiny(**changes) -> TrainConfig:
    base = dict(
        name="tiny",
        urdf="models/urdf/planar3.urdf",
        task="x",
        metric="inverse_mass",
        hidden=[24, 16],
        normalise=True,
        epochs=16,
        steps_per_epoch=15,
        samples_per_epoch=128,
        val_samples=128,
        lr=1e-2,
        seed=3,
        threads=1,
        eval_samples=300,
    )
    base.update(changes)
    return TrainConfig.from_dict(base)


def test_short_run_lowers_the_loss():
    res = train(tiny(), progress=False)
    first, last = res.rows[0], res.rows[-1]  # step 0 = the initialised network
    assert last["val_loss"] < 0.6 * first["val_loss"], (first, last)
    assert last["train_loss"] < 0.6 * first["train_loss"], (first, last)


def test_identity_metric_2dof_short_run_lowers_the_loss():
    res = train(tiny(urdf="models/urdf/planar2.urdf", metric="identity", hidden=[16, 8]), progress=False)
    assert res.rows[-1]["val_loss"] < 0.5 * res.rows[0]["val_loss"]


def test_deterministic_for_a_seed():
    cfg = tiny(epochs=3)
    a, b = train(cfg, progress=False), train(cfg, progress=False)
    for pa, pb in zip(a.model.parameters(), b.model.parameters()):
        assert torch.equal(pa, pb)
    assert [r["val_loss"] for r in a.rows] == [r["val_loss"] for r in b.rows]
    c = train(cfg.replace(seed=4), progress=False)
    assert not torch.equal(a.model.layers[0].weight, c.model.layers[0].weight)


def test_outputs_written(tmp_path):
    res = train(tiny(epochs=2), tmp_path, progress=False)
    for name in ("config.toml", "log.csv", "loss.png", "model.safetensors"):
        assert (tmp_path / name).stat().st_size > 0, name
    # The written config names the same URDF, relative to itself.
    loaded, cfg = TrainConfig.load(tmp_path / "config.toml"), tiny(epochs=2)
    assert Path(loaded.urdf).resolve() == Path(cfg.urdf).resolve()
    assert loaded.replace(urdf=cfg.urdf) == cfg
    rows = list(csv.DictReader((tmp_path / "log.csv").open()))
    assert len(rows) == 3 and float(rows[-1]["val_loss"]) == pytest.approx(res.final_val_loss, rel=1e-5)


def test_training_prints_whether_exact_coordinates_exist(capsys):
    """m ≥ 2: one line from osmc.integrability before training (xy on 3 joints: not involutive, use the
    projector); m = 1 is always involutive and prints nothing."""
    train(tiny(task="xy", metric="identity", epochs=1, steps_per_epoch=1), progress=False)
    lines = [ln for ln in capsys.readouterr().out.splitlines() if "span(A Jᵀ)" in ln]
    assert len(lines) == 1, lines
    assert "task xy, identity, 20 configurations" in lines[0] and "not involutive" in lines[0], lines[0]
    assert "projected_osmc" in lines[0] and "nullspace" in lines[0], lines[0]
    train(tiny(epochs=1, steps_per_epoch=1), progress=False)
    assert "span(A Jᵀ)" not in capsys.readouterr().out


def test_task_without_redundancy_refused():
    with pytest.raises(ConfigError, match="'task'"):
        train(tiny(urdf="models/urdf/planar2.urdf", task="xy"), progress=False)


def test_missing_urdf_refused():
    with pytest.raises(ConfigError, match="'urdf'"):
        train(tiny(urdf="models/urdf/nope.urdf"), progress=False)


def test_evaluation_statistics(tmp_path):
    from osmc_trainer.evaluate import evaluate

    train(tiny(), tmp_path, progress=False)
    ev = evaluate(tmp_path / "model.safetensors", out=tmp_path / "evaluation.json", figures=False, update_model=True)
    saved = json.loads((tmp_path / "evaluation.json").read_text())
    assert saved["sets"].keys() == {"all", "training"}
    for s in saved["sets"].values():
        t = s["task_vs_self_motion"]
        assert 0.0 <= t["p5_abs_dev_deg"] <= t["median_abs_dev_deg"] <= t["p95_abs_dev_deg"] <= 90.0
        assert t["pairs"] == 300 * 1 * 2  # K samples × m rows × r rows
        assert "self_motion_vs_self_motion" in s  # r = 2
    from osmc_trainer.export import read_metadata

    meta = read_metadata(tmp_path / "model.safetensors")
    assert meta["training"]["evaluation"]["training"]["task_vs_self_motion"] == ev["sets"]["training"]["task_vs_self_motion"]
    # both normalisations, and the domain, are recorded
    assert {"task_vs_self_motion_thesis", "self_motion_vs_self_motion_thesis"} <= saved["sets"]["training"].keys()
    assert saved["degenerate"] is False and meta["training"]["evaluation"]["degenerate"] is False
    assert meta["domain"] == {"q_min": [-3.141592653589793] * 3, "q_max": [3.141592653589793] * 3,
                              "min_sigma": 0.2, "task_min": None, "task_max": None}


def test_domain_stored_and_read_back_by_the_runtime(tmp_path):
    import osmc

    cfg = tiny(epochs=1, q_min=[0.0, -1.5, -1.5], q_max=[2.5, 2.0, 2.0], threshold=0.1, region_min=[-0.3], region_max=[0.3])
    train(cfg, tmp_path, progress=False)
    dom = osmc.Coordinates.load(str(tmp_path / "model.safetensors")).metadata["domain"]
    assert dom == {"q_min": [0.0, -1.5, -1.5], "q_max": [2.5, 2.0, 2.0], "min_sigma": 0.1, "task_min": [-0.3], "task_max": [0.3]}


def test_unit_scale_gives_a_radian_per_unit():
    from osmc_trainer.data import STREAM_EVAL, Sampler, load_chain

    cfg = tiny(epochs=2)
    res = train(cfg, progress=False)
    s = Sampler(cfg, load_chain(cfg), dtype=torch.float64)
    b = s.batch(2000, STREAM_EVAL, 7)  # other samples than the scaling set
    with torch.no_grad():
        ja = torch.cat([b.j, res.model.double().jacobian(b.q)], dim=1)
    motion = torch.linalg.vector_norm(torch.linalg.inv(ja)[:, :, 1:], dim=1).median(dim=0).values
    torch.testing.assert_close(motion, torch.ones(2, dtype=torch.float64), rtol=0.15, atol=0)
    assert res.record["output_scale"] is not None and len(res.record["output_scale"]) == 2


def test_degenerate_model_is_reported_not_perfect(tmp_path):
    """A network whose N vanishes scores 'cosine 0' under the loss's epsilon; the evaluation must
    call it degenerate and count its angles 90° off, not 0° off."""
    from osmc_trainer.evaluate import evaluate
    from osmc_trainer.export import load_model, read_metadata, save_model

    train(tiny(epochs=1), tmp_path, progress=False)
    path = tmp_path / "model.safetensors"
    model, _ = load_model(path)
    with torch.no_grad():
        model.layers[-1].weight.zero_()
    save_model(path, model, read_metadata(path))
    ev = evaluate(path, figures=False, update_model=False)
    assert ev["degenerate"] is True
    t = ev["sets"]["training"]
    assert t["degenerate"] and t["vanishing_row_fraction"] == 1.0
    assert t["task_vs_self_motion"]["median_abs_dev_deg"] == 90.0
    assert t["task_vs_self_motion_thesis"]["median_abs_dev_deg"] == 90.0


def test_training_into_a_vanishing_n_fails_clearly():
    from osmc_trainer.train import DegenerateModelError

    # A step size this large drives the tanh units into saturation: N ≡ 0 within a few steps.
    with pytest.raises(DegenerateModelError, match="vanish"):
        train(tiny(lr=1e10, epochs=3, hidden=[16]), progress=False)


def test_device_auto_trains_on_what_torch_has_and_cuda_without_gpu_is_refused():
    res = train(tiny(epochs=2, device="auto"), progress=False)
    expect = "cuda" if torch.cuda.is_available() else "cpu"
    assert res.record["device"] == expect
    assert all(p.device.type == "cpu" for p in res.model.parameters())  # handed back on the CPU for export
    if not torch.cuda.is_available():
        with pytest.raises(ConfigError, match="'device'.*no CUDA device"):
            train(tiny(epochs=1, device="cuda"), progress=False)


def test_compile_auto_compiles_long_runs_only():
    cfg = tiny()
    assert cfg.compile == "auto"
    assert not compiles(cfg, COMPILE_MIN_STEPS - 1) and compiles(cfg, COMPILE_MIN_STEPS)
    assert compiles(cfg.replace(compile="on"), 1)
    assert not compiles(cfg.replace(compile="off"), 10 * COMPILE_MIN_STEPS)
    assert train(tiny(epochs=1), progress=False).record["compiled"] is False  # 15 steps: eager


#: Compiled against eager training: inductor fuses the same float32 operations in another order, so
#: the runs agree to rounding, which 30 Adam steps at lr 1e-2 amplify to 2e-7 relative in the loss (measured).
COMPILED_LOSS_RTOL = 1e-4


def test_a_compiled_training_step_follows_the_eager_one():
    eager = train(tiny(epochs=2, compile="off"), progress=False)
    compiled = train(tiny(epochs=2, compile="on"), progress=False)
    assert compiled.record["compiled"] is True, "torch.compile fell back (see the warning)"
    for a, b in zip(eager.rows, compiled.rows):
        for key in ("train_loss", "val_loss"):
            assert b[key] == pytest.approx(a[key], rel=COMPILED_LOSS_RTOL), (key, a, b)
    for pa, pb in zip(eager.model.parameters(), compiled.model.parameters()):
        torch.testing.assert_close(pb, pa, rtol=1e-3, atol=1e-5)


def test_a_failed_compilation_warns_and_trains_from_the_same_state(monkeypatch):
    def no_compiler(fn):
        def fails(*args):
            raise RuntimeError("InductorError: no C++ compiler found\n(a long traceback)")

        return fails

    monkeypatch.setattr(train_module.torch, "compile", no_compiler)
    with pytest.warns(RuntimeWarning, match=r"torch.compile of the training step failed \(RuntimeError: InductorError: no C\+\+ compiler found\)"):
        fell_back = train(tiny(epochs=2, compile="on"), progress=False)
    assert fell_back.record["compiled"] is False
    monkeypatch.undo()
    eager = train(tiny(epochs=2, compile="off"), progress=False)
    assert [r["val_loss"] for r in fell_back.rows] == [r["val_loss"] for r in eager.rows]  # bit-equal: step 1 was redone
    for pa, pb in zip(eager.model.parameters(), fell_back.model.parameters()):
        assert torch.equal(pa, pb)


STEP_FAULTS = """
import resource, sys, torch
from osmc_trainer.train import keep_freed_memory
from osmc_trainer.model import CoordinateMLP
from osmc_trainer.loss import orthogonality_loss
if sys.argv[1] == "keep":
    assert keep_freed_memory()
torch.set_num_threads(1)
torch.manual_seed(0)
model = CoordinateMLP(4, 2, [1024, 512])
opt = torch.optim.Adam(model.parameters(), lr=1e-3, fused=True)
q, j = torch.rand(100, 4) * 6 - 3, torch.randn(100, 2, 4)
def step():
    opt.zero_grad(set_to_none=True)
    orthogonality_loss(j, model.jacobian(q), None, "thesis", "l2", 1.0).backward()
    opt.step()
for _ in range(10):
    step()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    step()
print((resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / 20)
"""


def test_freed_step_memory_is_kept_not_refaulted():
    import os
    import subprocess
    import sys
    from pathlib import Path

    if not sys.platform.startswith("linux"):
        pytest.skip("glibc malloc tuning is Linux-only")
    # The speed run's step (4-DoF, 1024/512, 100 samples) in a fresh process, whose allocation history
    # is the trainer's: glibc's defaults return its 0.4-2 MB blocks to the OS and fault them in again
    # (570-840 minor page faults per step measured); keep_freed_memory() keeps them for the next step.
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1] / "src"))
    def faults(mode: str) -> float:
        out = subprocess.run([sys.executable, "-c", STEP_FAULTS, mode], env=env, capture_output=True, text=True, check=True)
        return float(out.stdout.split()[-1])

    # Kept: 0-26 faults per step over repeated runs (pages Python's own allocator or the libraries map
    # and unmap), against 570-840 with glibc's defaults (`faults("default")`, run only on failure).
    kept = faults("keep")
    assert kept < 100, f"{kept} minor page faults per step with keep_freed_memory() (glibc's defaults: {faults('default')})"


def test_results_do_not_depend_on_the_speed_settings():
    # A constant lr runs without a scheduler; a "decay" from lr to lr_final = lr runs through LambdaLR
    # with factor 1: the same numbers, bit for bit.
    cfg = tiny(epochs=2, lr_final=None)
    a = train(cfg, progress=False)
    b = train(cfg.replace(lr_final=cfg.lr, lr_schedule="exponential"), progress=False)
    for pa, pb in zip(a.model.parameters(), b.model.parameters()):
        assert torch.equal(pa, pb)
    assert [r["val_loss"] for r in a.rows] == [r["val_loss"] for r in b.rows]
