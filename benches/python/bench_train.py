#!/usr/bin/env python3
"""Training-step throughput of the trainer against plain PyTorch transcriptions, run side by side.

The step is the thesis's hyper-parameter setting (sec. 5.3): 4-DoF arm, task xy, 1024/512 neurons,
100 samples, loss eq. 5.10 (thesis normalisation, l2, self term weight 1), one Adam step. Timed:

* ``trainer``: osmc_trainer's step as train.py runs it (``train.TrainingStep``: N by the layer-Jacobian
  product of model.py, fused Adam), in float32, in float32 through torch.compile (the compilation is
  outside the timed blocks: its warm-up steps) and with bf16 autocast;
* ``plain, autograd rows``: the transcription most users write — ``nn.Sequential``, N row by row with
  ``torch.autograd.grad(..., create_graph=True)``, the same loss, ``torch.optim.Adam``;
* ``plain, vmap(jacrev)``: the torch.func idiom for per-sample Jacobians.

Each figure is the best of ``--repeats`` timed blocks of ``--steps`` steps after a warm-up (best, not
median: on a shared machine the slow blocks are other jobs). Ratios are against the autograd-rows
transcription run in the same process. Measure on an idle machine (load average < 1).

With ``--whole-run`` it times instead the whole training loop of ``trainer/configs/speed_4dof_xy_hyper.toml``
(5000 steps with the per-epoch sampling, validation and logging) through ``osmc_trainer.train.train`` at the
config's settings (``--set key=value`` overrides them, e.g. ``--set precision=bf16``), and prints the wall
time beside the load average before and after. To compare two versions of the trainer, run each with
``PYTHONPATH=<its trainer/src>`` alternately.

Usage: python benches/python/bench_train.py [--threads 2] [--steps 50] [--repeats 5] [--omp-wait-policy=default|active|passive]
       python benches/python/bench_train.py --whole-run [--set key=value ...]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

#: OpenMP wait policy, set before torch is imported: "default" (the runtime's own: spin a while,
#: then sleep), "active" (spin) or "passive" (sleep at once). `--omp-wait-policy=X` on the command line.
WAIT_POLICY = next((a.split("=", 1)[1] for a in sys.argv[1:] if a.startswith("--omp-wait-policy=")), "default")
if WAIT_POLICY != "default":
    os.environ["OMP_WAIT_POLICY"] = WAIT_POLICY.upper()

import numpy as np  # noqa: E402
import torch  # noqa: E402
from release_wheel import require_release_wheel  # noqa: E402

import osmc  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
if not os.environ.get("PYTHONPATH"):  # an explicit PYTHONPATH chooses the trainer under test
    sys.path.insert(0, str(ROOT / "trainer" / "src"))

from osmc_trainer.data import Batch  # noqa: E402
from osmc_trainer.loss import orthogonality_loss  # noqa: E402
from osmc_trainer.model import CoordinateMLP  # noqa: E402
from osmc_trainer.train import TrainingStep  # noqa: E402

N, R, HIDDEN, SAMPLES = 4, 2, [1024, 512], 100


def data() -> tuple[torch.Tensor, torch.Tensor]:
    chain = osmc.PlanarChain.from_urdf(str(ROOT / "models" / "urdf" / "planar4.urdf"))
    q = np.asarray(chain.sample_configurations(SAMPLES, "xy", threshold=0.04, bounds=[(-np.pi, np.pi)] * N, seed=1))
    return torch.from_numpy(q).float(), torch.from_numpy(np.asarray(chain.jacobians(q, "xy"))).float()


def loss_of(j: torch.Tensor, n: torch.Tensor) -> torch.Tensor:
    return orthogonality_loss(j, n, None, "thesis", "l2", 1.0)


def trainer_step(q: torch.Tensor, j: torch.Tensor, bf16: bool, compiled: bool = False):
    """The trainer's own step (train.TrainingStep, as train() runs it) on the bench's batch."""
    torch.manual_seed(0)
    model = CoordinateMLP(N, R, HIDDEN)
    opt = torch.optim.Adam(model.parameters(), lr=1e-3, fused=True)
    step = TrainingStep(model, opt, lambda jj, n, a: loss_of(jj, n), bf16=bf16, compile_step=compiled)
    batch = Batch(q, j, None)
    return lambda: step(batch)


def plain_sequential() -> torch.nn.Module:
    torch.manual_seed(0)
    widths = [N, *HIDDEN]
    layers: list[torch.nn.Module] = []
    for a, b in zip(widths[:-1], widths[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.Tanh()]
    return torch.nn.Sequential(*layers, torch.nn.Linear(widths[-1], R))


def plain_rows_step(q: torch.Tensor, j: torch.Tensor):
    net = plain_sequential()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)

    def step() -> None:
        opt.zero_grad()
        qq = q.clone().requires_grad_(True)
        phi = net(qq)
        rows = [torch.autograd.grad(phi[:, k].sum(), qq, create_graph=True)[0] for k in range(R)]
        loss_of(j, torch.stack(rows, 1)).backward()
        opt.step()

    return step


def plain_vmap_step(q: torch.Tensor, j: torch.Tensor):
    from torch.func import functional_call, jacrev, vmap

    net = plain_sequential()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)

    def step() -> None:
        opt.zero_grad()
        params = dict(net.named_parameters())
        f = lambda x: functional_call(net, params, (x.unsqueeze(0),)).squeeze(0)  # noqa: E731
        loss_of(j, vmap(jacrev(f))(q)).backward()
        opt.step()

    return step


def best_rate(step, steps: int, repeats: int) -> float:
    for _ in range(5):
        step()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(steps):
            step()
        best = min(best, (time.perf_counter() - t0) / steps)
    return 1.0 / best


def main(argv: list[str] | None = None) -> int:
    require_release_wheel()
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--omp-wait-policy", choices=("default", "active", "passive"), default="default",
                    help="OMP_WAIT_POLICY for this process (write it as --omp-wait-policy=X; read before torch loads)")
    ap.add_argument("--whole-run", action="store_true", help="time the whole speed run through train() instead of single steps")
    ap.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="with --whole-run: override a config key")
    args = ap.parse_args(argv)
    if args.whole_run:
        return whole_run(args.overrides)
    torch.set_num_threads(args.threads)
    torch.set_flush_denormal(True)
    q, j = data()
    print(f"load average {os.getloadavg()[0]:.2f}; torch {torch.__version__}, {args.threads} threads, OMP wait policy {WAIT_POLICY}; "
          f"step: {N}-DoF xy, {HIDDEN}, {SAMPLES} samples")
    base = best_rate(plain_rows_step(q, j), args.steps, args.repeats)
    rows = [("plain, autograd rows (baseline)", base),
            ("plain, vmap(jacrev)", best_rate(plain_vmap_step(q, j), args.steps, args.repeats)),
            ("trainer, float32", best_rate(trainer_step(q, j, False), args.steps, args.repeats)),
            ("trainer, float32, torch.compile", best_rate(trainer_step(q, j, False, True), args.steps, args.repeats)),
            ("trainer, bf16 autocast", best_rate(trainer_step(q, j, True), args.steps, args.repeats))]
    print("| step | steps/s | 5000 steps (s) | × baseline |\n|---|---|---|---|")
    for name, rate in rows:
        print(f"| {name} | {rate:.1f} | {5000 / rate:.1f} | {rate / base:.2f} |")
    return 0


def whole_run(overrides: list[str]) -> int:
    """The speed run's whole training loop (train(), without evaluation and files), timed once."""
    import osmc_trainer
    from osmc_trainer.config import TrainConfig
    from osmc_trainer.train import train

    cfg = TrainConfig.load(ROOT / "trainer" / "configs" / "speed_4dof_xy_hyper.toml", overrides)
    before = os.getloadavg()
    res = train(cfg, None, progress=False)
    after = os.getloadavg()
    print(f"whole run ({osmc_trainer.__file__}): {cfg.epochs * cfg.steps_per_epoch} steps, {cfg.threads} threads, {cfg.precision}, "
          f"{'compiled' if res.record['compiled'] else 'eager'} (compile = {cfg.compile!r}): "
          f"{res.wall_time_s:.1f} s ({res.steps_per_s:.1f} steps/s); final train loss {res.final_train_loss:.4e}, "
          f"val loss {res.final_val_loss:.4e}; load average before {before[0]:.2f} / {before[1]:.2f}, after {after[0]:.2f} / {after[1]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
