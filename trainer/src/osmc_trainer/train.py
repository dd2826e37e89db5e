"""The training loop, thesis Algorithm 2: per epoch fresh samples (Algorithm 1 through osmc), J and A
from osmc, ``steps_per_epoch`` Adam steps on eq. 5.11, then the loss on fresh validation samples."""

from __future__ import annotations

import csv
import ctypes
import math
import platform
import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from tqdm import tqdm

import osmc

from . import export, plots
from .config import ConfigError, TrainConfig, task_letters
from .data import STREAM_TRAIN, STREAM_VAL, Batch, Sampler, load_chain
from .loss import orthogonality_loss
from .model import CoordinateMLP
from .paths import relative_to

LOG_FIELDS = ["epoch", "step", "train_loss", "train_loss_mean", "val_loss", "lr", "elapsed_s"]


@dataclass
class TrainResult:
    model: CoordinateMLP
    rows: list[dict[str, Any]]
    wall_time_s: float
    steps_per_s: float
    out_dir: Path | None
    record: dict[str, Any] = field(default_factory=dict)

    @property
    def final_train_loss(self) -> float:
        return float(self.rows[-1]["train_loss"])

    @property
    def final_val_loss(self) -> float:
        return float(self.rows[-1]["val_loss"])


def training_device(cfg: TrainConfig) -> torch.device:
    """The device of the training steps: cfg.device, with "auto" → cuda if torch has one, else cpu."""
    if cfg.device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise ConfigError("key 'device': 'cuda' requested, but torch finds no CUDA device (torch.cuda.is_available() is False); use 'cpu' or 'auto'")
    return torch.device(cfg.device)


#: glibc's mallopt parameters (malloc.h).
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
#: Blocks below this come from the heap, not from a fresh mmap (glibc's maximum on 64-bit, 32 MiB).
MMAP_THRESHOLD = 32 << 20
#: Free memory at the top of the heap that glibc keeps for reuse instead of returning it to the OS.
TRIM_THRESHOLD = 256 << 20


def keep_freed_memory() -> bool:
    """Make glibc keep the memory of freed tensors for the next step instead of returning it to the OS.

    A training step allocates and frees activations, Jacobian products and gradients of 0.4–2 MB each
    (1024/512 network, 100 samples). Under glibc's adaptive defaults such blocks are mmap'ed and
    unmapped, or trimmed off the heap top, again and again: 400–860 minor page faults per step on the
    4-DoF speed run (trainer/configs/speed_4dof_xy_hyper.toml), each a zeroed page, and with two threads
    every unmap also interrupts the other core (TLB shootdown). Fixed thresholds stop that: 0–26 faults
    per step, 11–13 % less CPU time per step with 1 thread, bit-equal results. Process-wide, like the
    torch thread settings beside it; True if applied, False where malloc is not glibc's (nothing done)."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    if not hasattr(libc, "gnu_get_libc_version"):  # musl etc.: no such tuning
        return False
    return bool(libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD))


def setup_torch(cfg: TrainConfig) -> None:
    keep_freed_memory()
    torch.set_num_threads(cfg.threads)
    # Adam's second-moment estimates underflow into denormals, which are ~100x slower on x86.
    torch.set_flush_denormal(True)
    torch.manual_seed(cfg.seed)


def build_model(cfg: TrainConfig, n: int, r: int, bounds: list[tuple[float, float]]) -> CoordinateMLP:
    if cfg.normalise:
        lo = torch.tensor([b[0] for b in bounds], dtype=torch.float64)
        hi = torch.tensor([b[1] for b in bounds], dtype=torch.float64)
        # (q - centre) * 2/(hi - lo) maps the sampling box onto [-1, 1]^n, where Xavier init is meant to work.
        return CoordinateMLP(n, r, cfg.hidden, (lo + hi) / 2, 2.0 / (hi - lo))
    return CoordinateMLP(n, r, cfg.hidden)


def train(cfg: TrainConfig, out_dir: str | Path | None = None, progress: bool = True) -> TrainResult:
    """Train one model; with ``out_dir`` write config.toml, log.csv, loss.png and model.safetensors."""
    setup_torch(cfg)
    chain = load_chain(cfg)
    n, m = chain.dof, len(task_letters(cfg.task, cfg.robot))
    r = n - m
    if r < 1:
        raise ConfigError(f"key 'task': '{cfg.task}' has m = {m} coordinates, the robot has n = {n} joints; need m < n")
    device = training_device(cfg)
    sampler = Sampler(cfg, chain, device=device)
    if m >= 2:
        print(integrability_line(chain, cfg, sampler.bounds))
    model = build_model(cfg, n, r, sampler.bounds).to(device)
    optimiser = torch.optim.Adam(model.parameters(), lr=cfg.lr, fused=True)
    total = cfg.epochs * cfg.steps_per_epoch
    # A constant step size needs no scheduler (its per-step Python would set the same lr again).
    schedule = None if cfg.lr_final is None else torch.optim.lr_scheduler.LambdaLR(optimiser, lr_factor(cfg, total))
    loss_terms = lambda j, n_jac, a: orthogonality_loss(j, n_jac, a, cfg.normalisation, cfg.residual, cfg.self_weight)  # noqa: E731
    loss_of = lambda b, n_jac: loss_terms(b.j, n_jac, b.a)  # noqa: E731

    out = Path(out_dir) if out_dir is not None else None
    log = None
    # What the outputs record: the config with its URDF relative to the output directory, where
    # config.toml and model.safetensors are (docs/logs.md, "Paths").
    written = cfg
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        written = cfg.replace(urdf=relative_to(cfg.urdf, out))
        written.save(out / "config.toml")
        log = CsvLog(out / "log.csv")

    # bf16 autocast runs the network's GEMMs on bfloat16 (AMX/AVX512-BF16) with float32 accumulation;
    # the loss, the optimiser state and every evaluation stay float32.
    step = TrainingStep(model, optimiser, loss_terms, bf16=cfg.precision == "bf16", compile_step=compiles(cfg, total))
    if step.compiled and progress:
        tqdm.write(f"{cfg.name}: compiling the training step with torch.compile (about a minute the first time, seconds once cached)")
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    with torch.no_grad():  # step 0: the initialised network on the first epoch's data and the first validation set
        first = sampler.batch(cfg.samples_per_epoch, STREAM_TRAIN, 0)
        val0 = sampler.batch(cfg.val_samples, STREAM_VAL, 0)
        loss0 = float(loss_of(first, model.jacobian(first.q)))
        rows.append({"epoch": 0, "step": 0, "train_loss": loss0, "train_loss_mean": loss0,
                     "val_loss": float(loss_of(val0, model.jacobian(val0.q))),
                     "lr": cfg.lr, "elapsed_s": 0.0})
    if log is not None:
        log.write(rows[-1])
    bar = tqdm(range(cfg.epochs), desc=cfg.name, disable=not progress, dynamic_ncols=True)
    for epoch in bar:
        batch = first if epoch == 0 else sampler.batch(cfg.samples_per_epoch, STREAM_TRAIN, epoch)
        running = torch.zeros((), device=device)
        for _ in range(cfg.steps_per_epoch):
            running += step(batch)
            if schedule is not None:
                schedule.step()
        with torch.no_grad():
            train_loss = float(loss_of(batch, model.jacobian(batch.q)))
            val = sampler.batch(cfg.val_samples, STREAM_VAL, epoch + 1)
            n_val = model.jacobian(val.q)
            val_loss = float(loss_of(val, n_val))
            degenerate = vanishing_rows(n_val)
        if not (math.isfinite(train_loss) and math.isfinite(val_loss)):
            raise FloatingPointError(f"loss became non-finite at epoch {epoch}: train {train_loss}, val {val_loss}")
        if degenerate:
            # A vanishing row of N scores as "orthogonal" (cosine 0/0 → 0) but is no coordinate at all.
            raise DegenerateModelError(
                f"epoch {epoch + 1}: row(s) {degenerate} of N vanish on the validation set (median |n_j| below "
                f"{DEGENERATE_ROW_NORM:.0e}): the network collapsed to a constant coordinate; lower lr (now {cfg.lr:g})"
            )
        rows.append(
            {
                "epoch": epoch + 1,
                "step": (epoch + 1) * cfg.steps_per_epoch,
                "train_loss": train_loss,
                "train_loss_mean": float(running) / cfg.steps_per_epoch,
                "val_loss": val_loss,
                "lr": optimiser.param_groups[0]["lr"],
                "elapsed_s": time.perf_counter() - start,
            }
        )
        bar.set_postfix(train=f"{train_loss:.3e}", val=f"{val_loss:.3e}")
        if log is not None:
            log.write(rows[-1])
    wall = time.perf_counter() - start
    model = model.cpu()  # export and evaluation run on the CPU
    sampler.device = torch.device("cpu")
    scale = unit_output_scale(model, sampler, cfg) if cfg.unit_scale else None
    result = TrainResult(model, rows, wall, total / wall, out)
    result.record = {
        "config": written.to_dict(),
        "final_train_loss": result.final_train_loss,
        "final_val_loss": result.final_val_loss,
        "total_steps": total,
        "wall_time_s": wall,
        "steps_per_s": result.steps_per_s,
        "output_scale": None if scale is None else [float(s) for s in scale],
        "machine": f"{platform.machine()} {platform.python_implementation()} {platform.python_version()}, torch {torch.__version__}, "
                   + (f"{cfg.threads} threads" if device.type == "cpu" else torch.cuda.get_device_name(device)),
        "device": device.type,
        "compiled": step.compiled,
    }
    if out is not None:
        assert log is not None
        log.close()
        plots.loss_curves(rows, out / "loss.png", f"{cfg.name}: {n}-DoF, task {cfg.task}, {cfg.metric}, {cfg.hidden}")
        domain = export.domain_metadata(sampler.bounds, cfg.threshold, sampler.region)
        meta = export.build_metadata(model, export.robot_metadata(chain, written, sampler.bounds), cfg.task, cfg.metric, result.record, domain)
        export.save_model(out / "model.safetensors", model, meta, cfg.export_dtype)
    return result


#: Configurations of the integrability check printed before training (≈ 10 ms for the Panda).
INTEGRABILITY_SAMPLES = 20
#: Smallest σ_min(J) of those configurations (the frame of span(A Jᵀ) needs J of full rank).
INTEGRABILITY_MIN_THRESHOLD = 1e-3


def integrability_line(chain: osmc.PlanarChain | osmc.SpatialChain, cfg: TrainConfig, bounds: list[tuple[float, float]]) -> str:
    """One line: do exact orthogonal coordinates exist for this task and metric (``osmc.integrability``,
    the twist of span(A Jᵀ) over a few configurations of the training box)? For m ≥ 2 generically not
    (Frobenius): the loss then has a floor, and the line names the controller to use instead."""
    try:
        res = osmc.integrability(chain, cfg.task, cfg.metric, samples=INTEGRABILITY_SAMPLES, seed=cfg.seed, bounds=bounds,
                                 threshold=max(cfg.threshold, INTEGRABILITY_MIN_THRESHOLD))
    except osmc.OsmcError as e:  # a diagnostic only: never stops a training run
        return f"{cfg.name}: integrability check skipped ({e})"
    verdict = "involutive" if res["involutive"] else "not involutive"
    return (f"{cfg.name}: twist of span(A Jᵀ), task {cfg.task}, {cfg.metric}, {res['samples']} configurations: median "
            f"{res['median']:.3g}, max {res['max']:.3g} — {verdict}; {res['recommendation']}")


#: compile = "auto" compiles the training step of runs of at least this many steps. On the 2-core CPU
#: torch.compile (inductor) takes ≈ 35–45 s the first time and ≈ 4 s from its on-disk cache, and saves
#: ≈ 2.7 ms of a ≈ 15 ms step of the 4-DoF speed run (1.14× on the whole run from a warm cache;
#: benches/BASELINES.md, "torch.compile of the training step"): a cold cache is paid back after
#: ≈ 15000 steps, so only runs as long as the shipped models' (2·10⁴ steps) compile by default.
COMPILE_MIN_STEPS = 20000


def compiles(cfg: TrainConfig, total_steps: int) -> bool:
    """Whether the training step goes through torch.compile: compile = "on", or "auto" on a run of at
    least COMPILE_MIN_STEPS steps (a shorter one would spend longer compiling than it saves)."""
    return cfg.compile == "on" or (cfg.compile == "auto" and total_steps >= COMPILE_MIN_STEPS)


class TrainingStep:
    """One step of Algorithm 2 (lines 7–9): N_θ on the batch (its GEMMs in bf16 under autocast if
    asked), the loss eq. 5.11, its gradient and one Adam step. With ``compile_step`` the loss and its
    backward run as the kernels torch.compile fuses from them (the optimiser step is fused already).

    A compilation that fails — inductor finds no C++ compiler, a platform torch.compile does not
    support — warns once and the run goes on eagerly from the same state: the failure comes in the
    first step's forward or backward, before the optimiser has moved, and that step is redone."""

    def __init__(
        self,
        model: CoordinateMLP,
        optimiser: torch.optim.Optimizer,
        loss_of: Callable[[torch.Tensor, torch.Tensor, torch.Tensor | None], torch.Tensor],
        bf16: bool = False,
        compile_step: bool = False,
    ) -> None:
        self.model, self.optimiser, self.loss_of, self.bf16 = model, optimiser, loss_of, bf16
        #: Whether the steps run compiled (False again after a failed compilation).
        self.compiled = compile_step
        self._fn = torch.compile(self._loss) if compile_step else self._loss
        self._untried = compile_step

    def _loss(self, q: torch.Tensor, j: torch.Tensor, a: torch.Tensor | None) -> torch.Tensor:
        with torch.autocast(q.device.type, dtype=torch.bfloat16, enabled=self.bf16):
            n_jac = self.model.jacobian(q)
        return self.loss_of(j, n_jac.float(), a)

    def _backward(self, batch: Batch) -> torch.Tensor:
        self.optimiser.zero_grad(set_to_none=True)
        loss = self._fn(batch.q, batch.j, batch.a)
        loss.backward()
        return loss

    def __call__(self, batch: Batch) -> torch.Tensor:
        """One step on ``batch``; returns the loss before it (detached)."""
        if self._untried:
            self._untried = False
            try:
                loss = self._backward(batch)
            except Exception as e:  # noqa: BLE001 — any compiler failure; KeyboardInterrupt passes
                first = (str(e).strip().splitlines() or [""])[0][:200]
                warnings.warn(f"torch.compile of the training step failed ({type(e).__name__}: {first}); "
                              "training without it (set compile = \"off\" to skip the attempt)", RuntimeWarning, stacklevel=2)
                self._fn, self.compiled = self._loss, False
                loss = self._backward(batch)
        else:
            loss = self._backward(batch)
        self.optimiser.step()
        return loss.detach()


#: A row of N whose median norm over a batch is below this is "vanishing": the coordinate is constant.
#: Trained rows are O(0.1–10); float32 rounding noise of a zero network is ~1e-38.
DEGENERATE_ROW_NORM = 1e-8


class DegenerateModelError(RuntimeError):
    """Training ended in a model whose N has a vanishing row (a constant coordinate)."""


def vanishing_rows(n_jac: torch.Tensor) -> list[int]:
    """Rows j of N (K, r, n) whose median norm over the batch is below DEGENERATE_ROW_NORM."""
    med = torch.linalg.vector_norm(n_jac, dim=-1).median(dim=0).values
    return [int(i) for i in torch.nonzero(~(med >= DEGENERATE_ROW_NORM)).flatten()]


def unit_output_scale(model: CoordinateMLP, sampler: Sampler, cfg: TrainConfig) -> torch.Tensor:
    """Scale the last layer so that a unit step of each ξ_j moves the joints by a median of one
    radian over fresh domain samples; returns the factors applied (ξ_j ← s_j ξ_j).

    The joint motion per unit ξ_j (x and the other ξ held) is the column c_j = J_a⁻¹ e_{m+j} of the
    inverse augmented Jacobian J_a = [J; N] (eq. 6.8); scaling ξ_j by s divides it by s, so
    s_j = median |c_j|. With it, gains and jumps in ξ compare with joint-space ones."""
    with torch.no_grad():
        batch = sampler.batch(max(cfg.val_samples, 1000), STREAM_VAL, cfg.epochs + 1)
        n_jac = model.jacobian(batch.q).double()
        m = batch.j.shape[1]
        ja = torch.cat([batch.j.double(), n_jac], dim=1)  # (K, n, n)
        keep = torch.linalg.matrix_rank(ja) == ja.shape[-1]  # singular J_a has no finite motion
        cols = torch.linalg.inv(ja[keep])[:, :, m:]  # (K', n, r): dq/dξ_j
        scale = torch.linalg.vector_norm(cols, dim=1).median(dim=0).values.float()
        last = model.layers[-1]
        last.weight.mul_(scale.unsqueeze(1))
        last.bias.mul_(scale)
    return scale


def lr_factor(cfg: TrainConfig, total: int):
    """The step-size factor after k steps: 1 without lr_final, else exponential or cosine to lr_final/lr."""
    if cfg.lr_final is None:
        return lambda k: 1.0
    ratio, span = cfg.lr_final / cfg.lr, max(total - 1, 1)
    if cfg.lr_schedule == "cosine":
        return lambda k: ratio + (1.0 - ratio) * 0.5 * (1.0 + math.cos(math.pi * min(k, span) / span))
    decay = ratio ** (1.0 / span)
    return lambda k: decay**k


class CsvLog:
    """log.csv, one row per epoch, flushed as training goes (so a long run can be watched)."""

    def __init__(self, path: Path) -> None:
        self.file = path.open("w", newline="")
        self.writer = csv.DictWriter(self.file, fieldnames=LOG_FIELDS)
        self.writer.writeheader()

    def write(self, row: dict[str, Any]) -> None:
        self.writer.writerow({k: (f"{v:.6e}" if isinstance(v, float) else v) for k, v in row.items()})
        self.file.flush()

    def close(self) -> None:
        self.file.close()
