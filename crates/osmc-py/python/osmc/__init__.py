"""osmc: orthogonal self-motion coordinates for redundant robot arms (planar and spatial).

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
    COUPLING_MIN_TRAVEL_RAD,
    DEBUG_ASSERTIONS,
    LOG_FIELDS,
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
    __version__,
    controller_parameters,
    controllers,
    coupling_per_rad,
    integrability,
    nullspace_joint_impedance,
    sigma_min,
    task_accelerations,
)
from osmc._osmc import simulate as _simulate
from osmc._osmc import simulate_many as _simulate_many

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
    "COUPLING_MIN_TRAVEL_RAD",
    "DEBUG_ASSERTIONS",
    "LOG_FIELDS",
    "__version__",
    "controller_parameters",
    "controllers",
    "coupling_per_rad",
    "integrability",
    "nullspace_joint_impedance",
    "sigma_min",
    "simulate",
    "simulate_many",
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


def simulate_many(scenario, q0=None, samples=100, spread=0.3, seed=0, jobs=0, model=None, duration=None):
    """Run a scenario from many initial configurations at once (``osmc sweep``): all cores,
    no logs, one row of metrics per run — how the decoupling is measured across a model's
    domain rather than on one schedule.

    Args:
        scenario: path of the scenario file. Schedules written as offsets (``dx``, ``dxi``)
            move every run by the same amounts from its own start.
        q0: the initial configurations, an array (runs × n). Without it, ``samples``
            configurations are drawn around the scenario's start (``initial.q0``, or the IK
            solution of ``initial.x0``), each joint offset uniformly by up to ``spread`` rad;
            the first run is the start itself.
        samples, spread, seed: the draw when ``q0`` is not given.
        jobs: worker threads (0: one per core).
        model: coordinate model file replacing the scenario's ``coordinates.model``.
        duration: simulated seconds per run replacing the scenario's duration.

    Returns:
        dict with one entry per run in the order of the configurations: ``q0`` (runs × n),
        ``ok`` (bool), ``coupling_per_rad`` (max over the ξ-only phases of the peak task
        deviation over the joint travel; NaN where no phase moved the joints by 0.05 rad),
        ``peak_task_deviation``, ``peak_self_deviation`` (over the task-only phases),
        ``max_settling_time`` (NaN if a phase did not settle), ``left_domain`` (1/0, NaN
        without a domain), ``wall_time``, ``reason`` (list of str); and ``name``,
        ``duration``, ``jobs``, ``wall_s`` (the whole sweep).

    Raises:
        OsmcValueError: a malformed scenario, ``q0`` of the wrong shape, bad counts.
        OsmcFileError: a missing file.
        KeyboardInterrupt: Ctrl-C (checked every 50 ms).

    Example:
        >>> t = osmc.simulate_many("scenarios/b_interleaved_3dof_zeta07.toml", samples=8, duration=5.0)  # doctest: +SKIP
        >>> float(np.nanmedian(t["coupling_per_rad"]))  # doctest: +SKIP
    """
    import os

    return _simulate_many(
        os.fspath(scenario), q0, samples, spread, seed, jobs,
        None if model is None else os.fspath(model), duration,
    )
