"""SIGINT, SIGTERM and SIGHUP end a run the same way: as an :class:`Interrupted` exception (a
``KeyboardInterrupt``), so that the output folder is left as it was and the partial outputs are
moved to ``<out>.incomplete/`` (outdir.Staging), with exit code 128 + the signal's number.

A signal that the process inherited as ignored (``nohup`` ignores SIGHUP, a shell's ``&`` SIGINT)
stays ignored. While the output folders are being swapped (:func:`deferred`) a signal is held and
raised when the swap is done, so that it cannot leave them half-moved.
"""

from __future__ import annotations

import contextlib
import signal
from collections.abc import Iterator

HANDLED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

_deferring = False
_pending: int | None = None


class Interrupted(KeyboardInterrupt):
    """The run was stopped by a signal (``signum``); exit code 128 + signum."""

    def __init__(self, signum: int) -> None:
        self.signum = signum
        self.signal_name = signal.Signals(signum).name
        super().__init__(self.signal_name)

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


def _handler(signum: int, frame: object) -> None:
    global _pending
    if _deferring:
        if _pending is None:
            _pending = signum
        return
    raise Interrupted(signum)


def install() -> dict[int, object]:
    """Handle SIGINT, SIGTERM and SIGHUP as :class:`Interrupted`, except those inherited as ignored and
    those already handled so; returns the handlers replaced, for :func:`restore`."""
    replaced: dict[int, object] = {}
    for sig in HANDLED:
        try:
            current = signal.getsignal(sig)
            if current == signal.SIG_IGN or current is _handler:
                continue
            signal.signal(sig, _handler)
            replaced[sig] = current
        except (ValueError, OSError):  # not the main thread, or a platform without the signal
            pass
    return replaced


def restore(replaced: dict[int, object]) -> None:
    """Put back the handlers :func:`install` replaced (a caller of ``cli.main`` in its own process gets
    its signals back, and no longer held)."""
    global _deferring, _pending
    if not replaced:
        return
    for sig, handler in replaced.items():
        try:
            signal.signal(sig, handler)
        except (ValueError, OSError, TypeError):
            pass
    _deferring, _pending = False, None


def exit_code(exc: KeyboardInterrupt) -> int:
    """128 + the signal's number: 130 for SIGINT (and a plain KeyboardInterrupt), 143 SIGTERM, 129 SIGHUP."""
    return exc.exit_code if isinstance(exc, Interrupted) else 128 + signal.SIGINT


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold SIGINT/SIGTERM/SIGHUP (when :func:`install` handles them) during the block; raise the first
    that arrived as :class:`Interrupted` afterwards, unless the block is already raising."""
    global _deferring, _pending
    outer = _deferring
    _deferring = True
    raising = True
    try:
        yield
        raising = False
    finally:
        _deferring = outer
        if not outer:
            signum, _pending = _pending, None
            if signum is not None and not raising:
                raise Interrupted(signum)


def hold_all() -> None:
    """From now on hold every handled signal (the process is ending and reporting why)."""
    global _deferring
    _deferring = True
