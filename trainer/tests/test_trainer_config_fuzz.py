"""Fuzzing the config loader: mutated TOML files and ``--set`` values, seeded and bounded.

Every outcome must be a valid config (which then survives its own round trip through config.toml)
or a ConfigError with a message — never another exception type. Through the command line, every
refused config exits 2 with ``error: ...`` and no traceback, before torch is imported."""

from __future__ import annotations

import io
import random
import time
import tomllib
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import pytest

from osmc_trainer.config import ConfigError, TrainConfig, _toml_value

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))
KEYS = sorted(TrainConfig.__dataclass_fields__) + ["bogus", "name ", "Epochs", ""]
#: Iterations of each fuzz loop; the whole file runs in a few seconds.
ROUNDS = 600
#: The loop's wall-time bound (s): a loader that got slow on some input would show here.
TIME_LIMIT = 20.0
ALPHABET = 'abcxyz019 _-+.=[]{}",\'#\n\t\\/:eE\x00\x7fé∞'


def _random_value(rng: random.Random, depth: int = 0):
    kind = rng.randrange(12 if depth < 3 else 8)
    if kind == 0:
        return rng.randint(-3, 3)
    if kind == 1:
        return rng.choice([0, 1, 2**31, 2**63 - 1, -(2**63), 10**5])
    if kind == 2:
        return rng.choice([0.0, -0.0, 1e-300, 1e300, 3.5, -1.5, float("inf"), float("-inf"), float("nan"), 8.5])
    if kind == 3:
        return rng.choice([True, False])
    if kind in (4, 5):
        return "".join(rng.choice(ALPHABET) for _ in range(rng.randrange(0, 12)))
    if kind == 6:
        return rng.choice(["x", "xy", "pose", "identity", "inverse_mass", "planar", "spatial", "cosine", "auto", "/abs", "..", "a/b", ""])
    if kind == 7:
        return rng.choice([[], [8], [8, 4], [0], [-1.0], [1.5]])
    if kind in (8, 9):
        return [_random_value(rng, depth + 1) for _ in range(rng.randrange(0, 4))]
    if kind == 10:
        return {"k": _random_value(rng, depth + 1)}
    return "1979-05-27T07:32:00Z"  # a datetime (written raw below)


def _toml(value) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if value == "1979-05-27T07:32:00Z":
        return value
    return _toml_value(value)


def _mutate_text(rng: random.Random, text: str) -> str:
    lines = text.splitlines()
    for _ in range(rng.randrange(1, 4)):
        op = rng.randrange(7)
        i = rng.randrange(len(lines)) if lines else 0
        if op == 0 and lines:  # a value replaced by a random one
            key = lines[i].split("=", 1)[0].strip() if "=" in lines[i] else rng.choice(KEYS)
            lines[i] = f"{key} = {_toml(_random_value(rng))}"
        elif op == 1:  # a key added (known, unknown or repeated)
            lines.insert(i, f"{rng.choice(KEYS) or 'x'} = {_toml(_random_value(rng))}")
        elif op == 2 and lines:
            del lines[i]
        elif op == 3 and lines:  # characters flipped
            s = list(lines[i])
            for _ in range(rng.randrange(1, 4)):
                if s:
                    s[rng.randrange(len(s))] = rng.choice(ALPHABET)
            lines[i] = "".join(s)
        elif op == 4 and lines:  # cut short
            lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)]
        elif op == 5:  # a table header, nesting or junk
            lines.insert(i, rng.choice(["[section]", "[[arr]]", "a.b = 1", "x = [" * 50, "= 3", "\ufeff", "key = '''"]))
        else:
            lines.insert(i, "".join(rng.choice(ALPHABET) for _ in range(rng.randrange(1, 20))))
    return "\n".join(lines) + rng.choice(["\n", ""])


PLAUSIBLE = ["epochs=2", "lr=3e-4", "hidden=[16, 8]", "normalise=true", "seed=5", "threads=1", "task=x",
             "lr_final=1e-5", "lr_final=none", "residual=l2", "compile=off", "name=tiny-1.0+b", "tip=none", "q_min=[-3]"]


def _random_override(rng: random.Random) -> str:
    if rng.random() < 0.4:
        return rng.choice(PLAUSIBLE)
    key = rng.choice(KEYS)
    if rng.random() < 0.5:
        raw = _toml(_random_value(rng))
    else:
        raw = "".join(rng.choice(ALPHABET) for _ in range(rng.randrange(0, 10)))
    return rng.choice([f"{key}={raw}", f"{key} = {raw}", raw, f"={raw}", f"{key}="])


def _outcome(path: Path, overrides: list[str]) -> TrainConfig | ConfigError:
    try:
        return TrainConfig.load(path, overrides)
    except ConfigError as e:
        assert str(e).strip(), "a ConfigError without a message"
        return e
    except Exception as e:  # noqa: BLE001 - the failure this test looks for
        pytest.fail(f"{type(e).__name__}: {e}\n--- config:\n{path.read_bytes()!r}\n--- overrides: {overrides!r}")


def _check_valid(cfg: TrainConfig, tmp_path: Path) -> None:
    # What the trainer saves beside a model (config.toml) reads back as the same config.
    assert TrainConfig.from_dict(tomllib.loads(cfg.to_toml())) == cfg


def test_mutated_config_files(tmp_path):
    rng = random.Random(20260101)
    texts = [p.read_text() for p in CONFIGS]
    start, valid, refused = time.monotonic(), 0, 0
    for k in range(ROUNDS):
        path = tmp_path / "c.toml"
        text = _mutate_text(rng, rng.choice(texts))
        data = text.encode("utf-8", "surrogatepass")
        if rng.random() < 0.05:
            data = data + rng.choice([b"\xff", b"\xe9", b"\x00"])
        path.write_bytes(data)
        res = _outcome(path, [])
        if isinstance(res, TrainConfig):
            valid += 1
            _check_valid(res, tmp_path)
        else:
            refused += 1
        assert time.monotonic() - start < TIME_LIMIT, f"fuzz loop too slow after {k} rounds"
    assert valid > 10 and refused > 100, (valid, refused)  # both kinds of outcome were exercised


def test_random_overrides(tmp_path):
    rng = random.Random(7)
    start, valid, refused = time.monotonic(), 0, 0
    for k in range(ROUNDS):
        overrides = [_random_override(rng) for _ in range(rng.randrange(1, 4))]
        res = _outcome(rng.choice(CONFIGS), overrides)
        if isinstance(res, TrainConfig):
            valid += 1
            _check_valid(res, tmp_path)
        else:
            refused += 1
        assert time.monotonic() - start < TIME_LIMIT, f"fuzz loop too slow after {k} rounds"
    assert valid > 10 and refused > 100, (valid, refused)


@pytest.fixture
def keep_signal_handlers():
    """main() installs the trainer's SIGINT/SIGTERM/SIGHUP handlers; give pytest its own back."""
    import signal

    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    yield
    for s, h in saved.items():
        signal.signal(s, h)


def test_refused_configs_exit_2_through_the_command_line(tmp_path, keep_signal_handlers):
    """In process (no torch import for a refused config): exit 2, one 'error:' message, no traceback."""
    from osmc_trainer.cli import main

    rng = random.Random(11)
    texts = [p.read_text() for p in CONFIGS]
    checked = 0
    while checked < 100:
        path = tmp_path / "c.toml"
        path.write_text(_mutate_text(rng, rng.choice(texts)))
        overrides = [_random_override(rng)] if rng.random() < 0.5 else []
        try:
            TrainConfig.load(path, overrides)
            continue  # valid: would train
        except ConfigError:
            pass
        args = ["train", str(path), "--out", str(tmp_path / "never"), "--quiet"]
        args += [f"--set={o}" for o in overrides]
        err, out = io.StringIO(), io.StringIO()
        try:
            with redirect_stderr(err), redirect_stdout(out):
                code = main(args)
        except SystemExit as e:  # argparse: an override that looks like an option ("--set -x")
            code = e.code
        assert code == 2, (args, err.getvalue())
        assert err.getvalue().startswith(("error:", "usage:")) and "Traceback" not in err.getvalue(), err.getvalue()
        assert not (tmp_path / "never").exists()
        checked += 1


def test_tomllib_sanity():
    """The fuzzer's own writer produces TOML for every value it draws (else it would test nothing)."""
    rng = random.Random(3)
    for _ in range(500):
        v = _random_value(rng)
        tomllib.loads(f"v = {_toml(v)}")
