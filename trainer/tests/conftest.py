import io
import os
import signal
import subprocess
import sys
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

# run from a source checkout without installing the package
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

ROOT = Path(__file__).resolve().parents[2]

# The tests interrupt child processes with SIGINT as Ctrl-C would. A shell that started this suite in
# the background set SIGINT to ignored, which every child would inherit (and rightly keep, as
# `nohup` users expect); a Python handler instead is reset to the default in each child.
signal.signal(signal.SIGINT, signal.default_int_handler)


def run_cli(*args, umask: int | None = None, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """`python -m osmc_trainer ARGS` run in this process, as a finished process would report it.

    A fresh interpreter pays the torch import (seconds on a small machine) for every call; the
    command's behaviour is `cli.main`'s either way. What only a process shows (signals during a run,
    `python -m` start-up) keeps its subprocess in the tests that check it. The umask, the working
    directory and the signal handlers are the caller's again afterwards."""
    from osmc_trainer.cli import main

    out, err = io.StringIO(), io.StringIO()
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    here = os.getcwd()
    mask = os.umask(umask) if umask is not None else None
    try:
        os.chdir(cwd)
        with redirect_stdout(out), redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as e:  # argparse's usage errors
                code = e.code if isinstance(e.code, int) else 2
    finally:
        os.chdir(here)
        if mask is not None:
            os.umask(mask)
        for s, h in handlers.items():
            signal.signal(s, h)
    return subprocess.CompletedProcess(["osmc_trainer", *map(str, args)], code, out.getvalue(), err.getvalue())
