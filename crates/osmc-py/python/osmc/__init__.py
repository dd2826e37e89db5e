"""osmc: orthogonal self-motion coordinates for redundant planar arms.

The compiled Rust runtime lives in the private module ``osmc._osmc``; everything public is
re-exported here.

Example:
    >>> import numpy as np, osmc
    >>> arm = osmc.PlanarChain([1/3, 1/3, 1/3])        # the thesis's 3-link arm, 1 kg links
    >>> Q = arm.sample_configurations(1000, "xy", seed=1)
    >>> J, Minv = arm.jacobians(Q, "xy"), arm.inverse_mass_matrices(Q)
    >>> J.shape, Minv.shape
    ((1000, 2, 3), (1000, 3, 3))
"""

from osmc._osmc import (
    AugmentedImpedance,
    AugmentedResolver,
    Controller,
    Coordinates,
    FeedforwardController,
    KinematicController,
    NullspaceImpedance,
    OsmcError,
    OsmcFileError,
    OsmcNumericalError,
    OsmcSamplingError,
    OsmcValueError,
    PlanarChain,
    Prefilter,
    PseudoInverseResolver,
    SpatialChain,
    TaskImpedance,
    LOG_FIELDS,
    __version__,
    controllers,
    nullspace_joint_impedance,
    sigma_min,
    task_accelerations,
)
from osmc._osmc import simulate as _simulate

__all__ = [
    "AugmentedImpedance",
    "AugmentedResolver",
    "Controller",
    "Coordinates",
    "FeedforwardController",
    "KinematicController",
    "NullspaceImpedance",
    "OsmcError",
    "OsmcFileError",
    "OsmcNumericalError",
    "OsmcSamplingError",
    "OsmcValueError",
    "PlanarChain",
    "Prefilter",
    "PseudoInverseResolver",
    "SpatialChain",
    "TaskImpedance",
    "LOG_FIELDS",
    "__version__",
    "controllers",
    "nullspace_joint_impedance",
    "sigma_min",
    "simulate",
    "task_accelerations",
]


def simulate(scenario, model=None, out=None, duration=None):
    """Run a scenario file (TOML, see docs/logs.md) with the RK4 closed loop of osmc-sim.

    Args:
        scenario: path of the scenario file (e.g. ``scenarios/b_interleaved_3dof_zeta07.toml``).
        model: coordinate model file replacing the scenario's ``coordinates.model``.
        out: MCAP log to write (Foxglove opens it); ``None`` writes no log.
        duration: simulated seconds replacing the scenario's duration.

    Returns:
        dict with ``name``, ``dims`` (n, m, r), ``log`` (path or None), ``metrics`` (dict:
        per-phase peak deviations, settling times, ...), ``failure`` (None, or why the run
        stopped — the arrays then hold what was simulated) and ``arrays``: one NumPy array
        (samples × width) per logged field (``osmc.LOG_FIELDS``): ``t``, ``q``, ``qd``, ``tau``, ``tau_ext``, ``x``,
        ``x_d``, ``x_set``, ``xi``, ``xi_d``, ``xi_set``, ``xdd_err``, ``xdd_curv``,
        ``xdd_cc``, ``energy`` (kinetic, potential, total), ``sigma_min``, ``in_domain``
        (1 while q lies inside the coordinate model's domain, 0 outside; ``metrics["domain"]``
        says when and why it left).

    Raises:
        OsmcValueError: the scenario is malformed (the message names the file and field),
            ``out`` is not a regular file (a directory, FIFO, device), or the run would keep
            more than ``MAX_KEPT_SAMPLES`` (2·10⁶) samples in memory.
        OsmcFileError: a file is missing or cannot be written.
        KeyboardInterrupt: Ctrl-C during the run (checked every 50 ms); the log at ``out`` is
            then finished with what was simulated and ``/status`` = "interrupted".

    Example:
        >>> import osmc
        >>> run = osmc.simulate("scenarios/p_passive_3dof.toml", duration=0.1)  # doctest: +SKIP
        >>> run["arrays"]["q"].shape[1]  # doctest: +SKIP
        3
    """
    import json
    import os

    run = _simulate(
        os.fspath(scenario),
        None if model is None else os.fspath(model),
        None if out is None else os.fspath(out),
        duration,
    )
    run["metrics"] = json.loads(run.pop("metrics_json"))
    return run
