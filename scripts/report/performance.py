"""The performance section: every figure a ratio against a baseline measured beside it."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import struct
import subprocess
import sys
import time
import tomllib
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .base import ROOT, THESIS_SPEED_RUN_S, Report, Section, fmt, guarded, say
from .runs import Run
from .training import read_log_csv


def read_safetensors(path: Path) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Minimal safetensors reader (8-byte header length, JSON header, raw little-endian data)."""
    raw = path.read_bytes()
    (hl,) = struct.unpack("<Q", raw[:8])
    header = json.loads(raw[8:8 + hl])
    meta = header.pop("__metadata__", {}) or {}
    dt = {"F32": np.float32, "F64": np.float64}
    out = {}
    for k, v in header.items():
        a, b = v["data_offsets"]
        out[k] = np.frombuffer(raw[8 + hl + a:8 + hl + b], dtype=dt[v["dtype"]]).reshape(v["shape"]).astype(np.float64)
    return out, meta


def mlp_layers(path: Path) -> tuple[list[tuple[np.ndarray, np.ndarray]], Any]:
    t, meta = read_safetensors(path)
    layers = []
    i = 0
    while f"layers.{i}.weight" in t:
        layers.append((t[f"layers.{i}.weight"], t[f"layers.{i}.bias"]))
        i += 1
    md = json.loads(meta.get("osmc", meta.get("metadata", "{}"))) if isinstance(meta, dict) and any(k in meta for k in ("osmc", "metadata")) else {}
    norm = md.get("normalisation") if isinstance(md, dict) else None
    return layers, norm


def numpy_phi_n(layers, norm, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ and N = ∂φ/∂q of the tanh MLP (eq. 5.5) in NumPy, as the product of layer Jacobians."""
    if norm:
        s = np.asarray(norm["scale"])
        a = (q - np.asarray(norm["offset"])) * s
        jac = np.diag(s)
    else:
        a = q
        jac = np.eye(q.shape[0])
    for w, b in layers[:-1]:
        a = np.tanh(w @ a + b)
        jac = (1.0 - a * a)[:, None] * (w @ jac)
    w, b = layers[-1]
    return w @ a + b, w @ jac


def timeit(fn: Callable[[], Any], min_time: float, max_reps: int = 100000) -> float:
    """Median seconds per call over batches lasting ~min_time/5 each."""
    fn()
    t0 = time.perf_counter()
    fn()
    one = max(time.perf_counter() - t0, 1e-7)
    reps = max(1, min(max_reps, int(min_time / 5 / one)))
    samples = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        samples.append((time.perf_counter() - t0) / reps)
    return float(np.median(samples))


def us(t: float) -> str:
    return f"{t * 1e6:.3g} µs" if t < 1e-3 else f"{t * 1e3:.3g} ms"


def section_performance(rep: Report, models_dir: Path, fast: bool, sim: tuple[float, float], runs: dict[str, Run], speed_steps: int) -> None:
    s = rep.add(Section(
        "Performance (measured in this run)",
        "Every figure is a ratio against a baseline measured beside it in the same process, on the shared "
        "2-core VM (other jobs running: absolute times vary by ±30 %, ratios less).",
    ))
    budget = 0.05 if fast else 1.0
    tab = ["| what | time | baseline | baseline time | speed-up |", "|---|---|---|---|---|"]

    def phi_n() -> None:
        import osmc

        path = models_dir / "m5_3dof_x_inverse_mass" / "model.safetensors"
        if not path.is_file():
            s.missing("φ + N, 3→512→256→2", "—", f"{path} missing")
            return
        co = osmc.Coordinates.load(str(path))
        layers, norm = mlp_layers(path)
        rng = np.random.default_rng(0)
        q = rng.uniform(-math.pi, math.pi, 3)
        phi_np, n_np = numpy_phi_n(layers, norm, q)
        err = max(float(np.max(np.abs(phi_np - co.phi(q)))), float(np.max(np.abs(n_np - co.jacobian(q)))))
        t_osmc = timeit(lambda: (co.phi(q), co.jacobian(q)), budget)
        t_np = timeit(lambda: numpy_phi_n(layers, norm, q), budget)
        tab.append(f"| φ + N, one q, osmc (Rust via Python) | {us(t_osmc)} | NumPy (layer-Jacobian product) | {us(t_np)} | {t_np / t_osmc:.1f}× |")
        Q = rng.uniform(-math.pi, math.pi, (200 if fast else 2000, 3))
        t_ob = timeit(lambda: (co.phis(Q), co.jacobians(Q)), budget, 50) / len(Q)
        tab.append(f"| φ + N, batched per sample, osmc `phis` + `jacobians` | {us(t_ob)} | the one-q NumPy call | {us(t_np)} | {t_np / t_ob:.1f}× |")
        try:
            import torch
            from torch.func import jacrev, vmap

            torch.set_num_threads(1)
            ws = [(torch.from_numpy(w), torch.from_numpy(b)) for w, b in layers]

            def f(x):
                if norm:
                    x = (x - torch.tensor(norm["offset"], dtype=torch.float64)) * torch.tensor(norm["scale"], dtype=torch.float64)
                for w, b in ws[:-1]:
                    x = torch.tanh(w @ x + b)
                return ws[-1][0] @ x + ws[-1][1]

            qt = torch.from_numpy(q)
            jf = jacrev(f)
            err = max(err, float((jf(qt) - torch.from_numpy(n_np)).abs().max()))
            with torch.no_grad():
                t_tj = timeit(lambda: (f(qt), jf(qt)), budget, 20000)
            tab.append(f"| φ + N, one q, osmc | {us(t_osmc)} | PyTorch `torch.func.jacrev` (1 thread, f64) | {us(t_tj)} | {t_tj / t_osmc:.1f}× |")
            Qt = torch.from_numpy(Q)
            vj = vmap(jacrev(f))
            with torch.no_grad():
                t_tb = timeit(lambda: (vmap(f)(Qt), vj(Qt)), budget, 50) / len(Q)
            tab.append(f"| φ + N, batched per sample, osmc | {us(t_ob)} | PyTorch `vmap(jacrev)` batched | {us(t_tb)} | {t_tb / t_ob:.1f}× |")
        except ImportError as e:
            tab.append(f"| φ + N vs PyTorch | not available: {e} | | | |")
        rep.notes.append(f"φ + N of model 5 agree between osmc, NumPy and PyTorch to {fmt(err)} (max abs).")
        # The controller step in Rust, measured in this run through the simulator: wall time per RK4 step
        # (4 controller evaluations, 4 forward dynamics, logging) of the ζ = 0.7 scenario.
        r = runs.get("b_interleaved_3dof_zeta07")
        if r is not None and r.ok and r.steps:
            w = float(r.metrics.get("wall_time", r.wall))
            per = w / r.steps
            tab.append(f"| one RK4 step of the closed loop (4 × augmented controller + forward dynamics, model 5, logging), Rust | {us(per)} | one "
                       f"NumPy φ + N (a fraction of one controller evaluation) | {us(t_np)} | {t_np / per:.2f}× (4 controller evaluations vs 1 NumPy φ + N) |")

    def mass() -> None:
        import osmc

        urdf = models_dir / "urdf" / "planar3.urdf"
        arm = osmc.PlanarChain.from_urdf(str(urdf)) if urdf.is_file() else osmc.PlanarChain([1 / 3] * 3)
        K = 1000 if fast else 10000
        Q = np.random.default_rng(1).uniform(-math.pi, math.pi, (K, 3))
        t_b = timeit(lambda: arm.mass_matrices(Q), budget, 50) / K
        t_1 = timeit(lambda: arm.mass_matrix(Q[0]), budget)
        try:
            import pinocchio as pin

            if not urdf.is_file():
                raise ImportError(f"{urdf} missing")
            model = pin.buildModelFromUrdf(str(urdf))
            data = model.createData()
            def pin_q(q: np.ndarray) -> np.ndarray:
                """Pinocchio's configuration: continuous joints (nq = 2) take (cos θ, sin θ)."""
                out, k = [], 0
                for j in list(model.joints)[1:]:
                    out += [math.cos(q[k]), math.sin(q[k])] if j.nq == 2 else [q[k]]
                    k += 1
                return np.array(out)

            PQ = [pin_q(qq) for qq in Q[:1000]]
            Mp = pin.crba(model, data, PQ[0])
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            d = float(np.max(np.abs(Mp - arm.mass_matrix(Q[0]))))
            rep.notes.append(f"Mass matrix of planar3.urdf: osmc vs Pinocchio crba differ by {fmt(d)} (max abs) at a random q.")

            def loop():
                for qq in PQ:
                    pin.crba(model, data, qq)

            t_p = timeit(loop, budget, 20) / 1000
            tab.append(f"| mass matrix per sample, osmc `mass_matrices` (batched, {K}) | {us(t_b)} | Pinocchio {pin.__version__} `crba` per call "
                       f"from Python | {us(t_p)} | {t_p / t_b:.1f}× |")
            tab.append(f"| mass matrix, one call, osmc `mass_matrix` | {us(t_1)} | Pinocchio `crba` per call | {us(t_p)} | {t_p / t_1:.2f}× |")
        except ImportError as e:
            tab.append(f"| mass matrix vs Pinocchio | not available: {e} | | | |")

    def training() -> None:
        cfg = ROOT / "trainer" / "configs" / "speed_4dof_xy_hyper.toml"
        if not cfg.is_file():
            s.missing("training steps/s (4-DoF hyper-parameter run)", "2.71 min on a GPU", f"{cfg} missing")
            return
        if speed_steps <= 0:
            s.missing("training steps/s (4-DoF hyper-parameter run)", "2.71 min on a GPU", "skipped (--speed-steps 0)")
            return
        c = tomllib.loads(cfg.read_text())
        total = int(c.get("epochs", 100)) * int(c.get("steps_per_epoch", 50))
        spe = int(c.get("steps_per_epoch", 50))
        epochs = max(1, -(-speed_steps // spe))
        steps = epochs * spe
        out = Path(os.environ.get("TMPDIR", "/tmp")) / f"osmc-report-speed-{os.getpid()}"
        shutil.rmtree(out, ignore_errors=True)
        cmd = [sys.executable, "-m", "osmc_trainer", "train", str(cfg), "--out", str(out), "--no-eval", "--quiet", "--set", f"epochs={epochs}"]
        say(f"training speed: {steps} of the {total} steps of {cfg.name}")
        t0 = time.perf_counter()
        p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=900)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            s.missing("training steps/s", "2.71 min on a GPU", f"trainer exit {p.returncode}: {(p.stderr.strip().splitlines() or [''])[-1]}")
            return
        rows = read_log_csv(out / "log.csv") if (out / "log.csv").is_file() else []
        el = rows[-1].get("elapsed_s") if rows else None
        el = el if el else wall
        sps = steps / el
        est = total / sps
        shutil.rmtree(out, ignore_errors=True)
        extra = "" if steps == total else f"; ran {steps} of {total} steps ({epochs} epochs) and extrapolated linearly"
        tab.append(f"| 4-DoF hyper-parameter run (1024/512, {total} steps, 100 samples/epoch), CPU, the trainer's default threads (one per physical "
                   f"core) | {sps:.1f} steps/s → {est:.0f} s for {total} steps{extra} | thesis, GPU | 162.6 s (2.71 min) | {THESIS_SPEED_RUN_S / est:.2f}× |")
        full = ROOT / "trainer" / "results" / "speed_4dof_xy_hyper" / "log.csv"
        fr: list[dict[str, float]] = []
        if full.is_file():
            fr = read_log_csv(full)
            if fr and fr[-1].get("elapsed_s"):
                fe, fs = fr[-1]["elapsed_s"], int(fr[-1].get("step", 0))
                tab.append(f"| the same run in full, recorded by the trainer (`trainer/results/speed_4dof_xy_hyper/log.csv`, not re-run) | {fs} "
                           f"steps in {fe:.0f} s = {fs / fe:.1f} steps/s | thesis, GPU | 162.6 s | {THESIS_SPEED_RUN_S / fe:.2f}× |")
        verdict = "yes: faster" if est < THESIS_SPEED_RUN_S else f"no: {est / THESIS_SPEED_RUN_S:.1f}× slower than the thesis's GPU"
        if full.is_file() and fr and fr[-1].get("elapsed_s") and (fr[-1]["elapsed_s"] < THESIS_SPEED_RUN_S) != (est < THESIS_SPEED_RUN_S):
            verdict = f"partly: {verdict} in this run, but the trainer's recorded full run took {fr[-1]['elapsed_s']:.0f} s (machine load differs)"
        s.row("training time of the 4-DoF hyper-parameter run", "2.71 min on a GPU", f"{est:.0f} s on 1 CPU thread ({sps:.1f} steps/s{extra})", verdict)

    guarded("φ + N timing", s, phi_n)
    guarded("mass matrix timing", s, mass)
    guarded("training speed", s, training)
    sim_t, wall = sim
    if wall > 0:
        tab.append(f"| simulation (all scenarios, RK4 1 ms, logging on) | {sim_t:.0f} s simulated in {wall:.1f} s | real time | {sim_t:.0f} s | "
                   f"{sim_t / wall:.1f}× real time |")
        for n in ("b_interleaved_3dof_zeta07", "a_kinematic_4dof"):
            r = runs.get(n)
            if r is not None and r.ok:
                w = float(r.metrics.get("wall_time", r.wall))
                tab.append(f"| simulation `{n}` | {r.duration:g} s simulated in {w:.1f} s | real time | {r.duration:g} s | {r.duration / w:.1f}× real time |")
        r = runs.get("b_interleaved_3dof_zeta07")
        if r is not None and r.ok:
            w = float(r.metrics.get("wall_time", r.wall))
            s.row("simulation speed, 3-DoF 512/256 model, 1 ms RK4", "(goal: ≥ 20× real time)", f"{r.duration / w:.1f}× real time",
                  "yes" if r.duration / w >= 20 else "no: below 20×")
    s.tables.append("\n".join(tab))
    base = ROOT / "benches" / "BASELINES.md"
    if base.is_file():
        txt = base.read_text()
        m = re.search(r"(?ms)^## Controllers.*?(?=^## |\Z)", txt)
        if m:
            s.tables.append(
                "Rust criterion figures for the controller step, quoted from `benches/BASELINES.md` (not re-measured here; "
                "`cargo bench -p osmc-benches --bench control`):\n\n" + "\n".join("> " + ln if ln else ">" for ln in m.group(0).strip().splitlines()[1:])
            )
        else:
            s.tables.append('`benches/BASELINES.md` has no "Controllers" section yet (criterion controller figures not available).')
