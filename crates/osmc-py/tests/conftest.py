"""Shared fixtures: random planar chains (reference parameters + the osmc object)."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))

# The tests interrupt child processes with SIGINT as Ctrl-C would. A shell that started this suite in
# the background set SIGINT to ignored, which every child would inherit (and rightly keep, as
# `nohup` users expect); a Python handler instead is reset to the default in each child.
signal.signal(signal.SIGINT, signal.default_int_handler)

import osmc  # noqa: E402

import osmc_reference as ref  # noqa: E402

#: Seeds of the random chains every cross-check runs on.
CHAIN_SEEDS = [0, 1, 2, 3, 4, 5]
#: Their numbers of joints (1 included: the degenerate chain).
CHAIN_DOFS = [1, 2, 3, 4, 5, 7]


def to_osmc(ch: ref.Chain) -> osmc.PlanarChain:
    return osmc.PlanarChain(ch.lengths, ch.masses, ch.com, ch.inertia, gravity=ch.gravity)


@pytest.fixture(params=list(zip(CHAIN_SEEDS, CHAIN_DOFS)), ids=lambda p: f"seed{p[0]}-n{p[1]}")
def chains(request) -> tuple[ref.Chain, osmc.PlanarChain, np.random.Generator]:
    seed, n = request.param
    rng = np.random.default_rng(seed)
    ch = ref.random_chain(rng, n, gravity=rng.uniform(0.0, 12.0))
    return ch, to_osmc(ch), rng
