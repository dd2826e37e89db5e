"""Command line: ``python -m osmc_trainer train CONFIG [--set key=value ...] [--out DIR] [--force]``
and ``python -m osmc_trainer evaluate MODEL_DIR_OR_FILE [--out FILE]``. Exit 0 ok, 2 bad input, 1 run
failed, 128 + the signal when interrupted (130 SIGINT/Ctrl-C, 143 SIGTERM, 129 SIGHUP).

``train`` writes into a staging folder and replaces ``--out`` only once training and evaluation
are complete (see :mod:`osmc_trainer.outdir`), and only if ``--out`` is absent, empty or a previous
training output (``--force``: anything but an input of the run); an interrupted or failed run leaves
``--out`` as it was and its partial outputs in ``<out>.incomplete/``. ``evaluate`` only reads the
model; it writes its evaluation where ``--out`` says."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import signals
from .config import ConfigError, TrainConfig


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"'{text}' is not an integer") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be a positive number of samples (got {value})")
    return value


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m osmc_trainer", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train a model from a TOML config")
    t.add_argument("config", help="TOML config (trainer/configs/*.toml)")
    t.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a config key (value parsed as TOML)")
    t.add_argument("--out", default=None, help="output directory (default: out/<name> under the repository root)")
    t.add_argument("--no-eval", action="store_true", help="skip the evaluation after training")
    t.add_argument("--no-figures", action="store_true", help="evaluate without drawing the evaluation's figures (angles, isolines, self-motion)")
    t.add_argument("--quiet", action="store_true", help="no progress bar and no diagnostics, only the result")
    t.add_argument("--force", action="store_true",
                   help="replace --out even if it is not a previous training output (never an input of the run)")
    e = sub.add_parser("evaluate", help="evaluate a trained model (directory or .safetensors file); the model is only read")
    e.add_argument("model")
    e.add_argument("--samples", type=_positive_int, default=None, help="samples per set (default: the config's eval_samples)")
    e.add_argument("--out", default=None, metavar="FILE",
                   help="write the evaluation (JSON) to FILE and its figures beside it (default: print only, write nothing)")
    e.add_argument("--force", action="store_true", help="with --out: replace FILE even if it is not an evaluation or used more samples")
    e.add_argument("--no-figures", action="store_true")
    f = sub.add_parser("front", help="train one config at several widths and depths and measure accuracy against cost (front.json, front.png)")
    f.add_argument("config", help="TOML config (trainer/configs/*.toml)")
    f.add_argument("--hidden", action="append", required=True, metavar="W,W,...", help="hidden widths of one architecture (repeat)")
    f.add_argument("--out", required=True, help="directory of the front: one trained model per architecture, front.json, front.png")
    f.add_argument("--reference", help="a trained model directory to compare with (the shipped model)")
    f.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help="override a config key of every run")
    f.add_argument("--jobs", type=_positive_int, default=1, help="trainings at once (each uses the config's threads)")
    f.add_argument("--no-timing", action="store_true", help="skip timing φ + N through the runtime")
    c = sub.add_parser("copy", help="copy a trained model folder, its recorded URDF paths rewritten for the new place")
    c.add_argument("src", help="a training output (a folder train wrote)")
    c.add_argument("dst", help="the new folder (absent, empty or a previous training output)")
    c.add_argument("--force", action="store_true", help="replace dst even if it is not a previous training output")
    s = sub.add_parser("summary", help="markdown table of trained models (directories with model.safetensors)")
    s.add_argument("dirs", nargs="+")
    return p


def _model_file(arg: str) -> Path:
    p = Path(arg)
    if p.is_dir():
        p = p / "model.safetensors"
    if not p.is_file():
        raise ConfigError(f"model '{arg}' not found (expected a .safetensors file or a directory containing model.safetensors)")
    return p


def _check_model(path: Path) -> None:
    """Refuse (exit 2) a model file that cannot be read or holds NaN/inf, naming the tensor."""
    import numpy as np
    from safetensors import safe_open

    try:
        with safe_open(str(path), framework="numpy") as f:
            for key in sorted(f.keys()):
                t = f.get_tensor(key)
                bad = ~np.isfinite(t)
                if bad.any():
                    idx = tuple(int(i) for i in np.argwhere(bad)[0])
                    raise ConfigError(f"model '{path}': tensor '{key}' holds {t[idx]} at index {list(idx)} "
                                      f"({int(bad.sum())} of {t.size} entries not finite); it cannot be evaluated")
    except ConfigError:
        raise
    except Exception as e:  # noqa: BLE001 - any parse failure of the file is bad input
        raise ConfigError(f"model '{path}' is not a readable safetensors file: {e}") from e


def main(argv: list[str] | None = None) -> int:
    replaced = signals.install()  # SIGTERM and SIGHUP end a run like Ctrl-C (an inherited SIG_IGN is kept)
    try:
        return _main(argv)
    finally:
        signals.restore(replaced)  # only where main() installed them (not under python -m, see __main__)


def _main(argv: list[str] | None) -> int:
    staging = None
    out: Path | None = None
    command = None
    try:
        args = _parser().parse_args(argv)
        command = args.command
        if args.command == "train":
            cfg = TrainConfig.load(args.config, args.overrides)  # refuse bad configs before importing osmc/torch
            from .outdir import Staging, check_target
            from .paths import repo_root

            out = Path(args.out) if args.out else repo_root() / "out" / cfg.name
            inputs = [Path(args.config), Path(cfg.urdf)]
            check_target(out, inputs, args.force)  # also before importing torch
            from .train import train

            staging = Staging(out, inputs, args.force)
            with staging as tmp:
                res = train(cfg, tmp, progress=not args.quiet)
                ev = None
                if not args.no_eval:
                    from .evaluate import evaluate

                    ev = evaluate(tmp / "model.safetensors", out=tmp / "evaluation.json", update_model=True, figures=not args.no_figures)
            print(f"trained {cfg.name}: final train loss {res.final_train_loss:.4e}, val loss {res.final_val_loss:.4e}, "
                  f"{res.wall_time_s:.1f} s, {res.steps_per_s:.1f} steps/s -> {out}")
            if ev is not None:
                _print_eval(ev, verbose=not args.quiet)
        elif args.command == "front":
            from .front import parse_hidden, run_front, table

            hiddens = [parse_hidden(h) for h in args.hidden]
            reference = None if args.reference is None else Path(args.reference)
            if reference is not None and not (reference / "evaluation.json").is_file():
                raise ConfigError(f"--reference {reference}: not a trained model directory (no evaluation.json)")
            doc = run_front(Path(args.config), hiddens, Path(args.out), reference, args.overrides, args.jobs, timing=not args.no_timing)
            print(table(doc))
        elif args.command == "copy":
            from .relocate import copy_model

            print(f"copied {args.src} -> {copy_model(Path(args.src), Path(args.dst), args.force)}")
        elif args.command == "summary":
            print(summary_table([Path(d) for d in args.dirs]))
        else:
            from .outdir import check_evaluation_target

            model = _model_file(args.model)
            _check_model(model)
            target = None if args.out is None else Path(args.out)
            if target is not None:
                check_evaluation_target(target, model, args.samples, args.force)  # before importing torch
            from .evaluate import evaluate

            _print_eval(evaluate(model, out=target, samples=args.samples, figures=not args.no_figures, force=args.force))
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        if type(e).__name__ == "OsmcFileError":  # a malformed URDF or model file: bad input
            print(f"error: {e}", file=sys.stderr)
            return 2
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        signals.hold_all()  # a second signal while reporting must not end in a traceback
        name = getattr(e, "signal_name", "SIGINT")
        if command == "train" and staging is not None and staging.committed:
            print(f"interrupted ({name}) after the run completed: '{out}' holds its results", file=sys.stderr)
        elif command == "train" and staging is not None:
            left = f"its partial outputs are in '{staging.left}'" if staging.left is not None else "it had written nothing"
            print(f"interrupted ({name}): '{out}' was left as it was; {left}", file=sys.stderr)
        else:
            print(f"interrupted ({name}) before anything was written", file=sys.stderr)
        return signals.exit_code(e)
    except Exception as e:  # noqa: BLE001 - report, exit 1
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


def _print_eval(ev: dict, verbose: bool = True) -> None:
    if ev.get("degenerate"):
        print("  DEGENERATE: a row of N vanishes in the model's domain (a constant coordinate); its angles count as 90 deg off")
    for key, s in ev["sets"].items():
        t, th = s["task_vs_self_motion"], s["task_vs_self_motion_thesis"]
        line = (f"  {key:9s}: |angle-90| in the metric: median {t['median_abs_dev_deg']:.3f} deg, 5% {t['p5_abs_dev_deg']:.3f}, "
                f"95% {t['p95_abs_dev_deg']:.3f}; thesis normalisation: median {th['median_abs_dev_deg']:.3f}, 95% {th['p95_abs_dev_deg']:.3f}")
        if "self_motion_vs_self_motion" in s:
            sm = s["self_motion_vs_self_motion"]
            line += f"; xi-vs-xi median {sm['median_abs_dev_deg']:.3f}, 95% {sm['p95_abs_dev_deg']:.3f}"
        print(line + f"; eq. 5.10 loss {s['loss']:.3e}")
    if verbose:
        print(f"  ({ev['samples']} samples per set; N from {ev['n_source']})")


def summary_table(dirs: list[Path]) -> str:
    """One markdown row per model: losses, |angle - 90°| statistics over both sets, time, steps/s."""
    from .export import read_metadata

    head = (
        "| model | final train loss | final val loss | median / 5% / 95% abs(angle-90) in the metric, domain [deg] "
        "| same, thesis normalisation [deg] | same, all samples (threshold 0) [deg] | xi-vs-xi, domain [deg] "
        "| training time [s] | steps/s |\n|---|---|---|---|---|---|---|---|---|"
    )
    rows = [head]
    for d in dirs:
        f = _model_file(str(d))
        t = read_metadata(f)["training"]
        ev = json.loads((f.parent / "evaluation.json").read_text())["sets"]

        def fmt(s: dict, key: str = "task_vs_self_motion") -> str:
            a = s.get(key)
            if a is None:
                return "—"
            return f"{a['median_abs_dev_deg']:.2f} / {a['p5_abs_dev_deg']:.2f} / {a['p95_abs_dev_deg']:.1f}"

        rows.append(
            f"| {f.parent.name} | {t['final_train_loss']:.2e} | {t['final_val_loss']:.2e} | {fmt(ev['training'])} "
            f"| {fmt(ev['training'], 'task_vs_self_motion_thesis')} | {fmt(ev['all'])} "
            f"| {fmt(ev['training'], 'self_motion_vs_self_motion')} | {t['wall_time_s']:.0f} | {t['steps_per_s']:.1f} |"
        )
    return "\n".join(rows)
