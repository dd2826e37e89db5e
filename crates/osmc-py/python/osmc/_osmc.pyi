"""Type stubs of the compiled module ``osmc._osmc`` (checked by ``python -m mypy.stubtest``)."""

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import Any, TypeAlias, final

import numpy as np
from numpy.typing import ArrayLike, NDArray

_Log: TypeAlias = tuple[NDArray[np.float64], dict[str, Any]]
_Gain: TypeAlias = float | ArrayLike

__all__ = [
    "AugmentedImpedance",
    "AugmentedResolver",
    "Controller",
    "FeedforwardController",
    "KinematicController",
    "NullspaceImpedance",
    "Prefilter",
    "PseudoInverseResolver",
    "SpatialChain",
    "TaskImpedance",
    "Coordinates",
    "OsmcError",
    "OsmcFileError",
    "OsmcNumericalError",
    "OsmcSamplingError",
    "OsmcValueError",
    "PlanarChain",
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

__version__: str
#: True for a wheel built with debug assertions (``OSMC_WHEEL_PROFILE=test``), which no bench should time.
DEBUG_ASSERTIONS: bool
LOG_FIELDS: list[str]
#: Joint travel (rad) a ξ-only phase must exceed to count in ``coupling_per_rad``.
COUPLING_MIN_TRAVEL_RAD: float

class OsmcError(Exception):
    """Base class of every error raised by osmc."""

class OsmcValueError(OsmcError, ValueError):
    """An argument has the wrong value, shape or dtype (the message names it)."""

class OsmcFileError(OsmcError, OSError):
    """A file could not be read, or its content (URDF, weights) is malformed."""

class OsmcSamplingError(OsmcError, RuntimeError):
    """The sampler accepted fewer samples than requested within its draw budget."""

class OsmcNumericalError(OsmcError, ArithmeticError):
    """A matrix is singular or not positive definite where it must be invertible."""

@final
class SpatialChain:
    @staticmethod
    def from_urdf(path: str | PathLike[str], tip: str | None = None, gravity: float = 9.81) -> SpatialChain: ...
    @staticmethod
    def from_urdf_string(text: str, tip: str | None = None, gravity: float = 9.81) -> SpatialChain: ...
    @property
    def dof(self) -> int: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def tip(self) -> str: ...
    @property
    def limits(self) -> NDArray[np.float64]: ...
    def frame_pose(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def joint_origins(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian(self, q: ArrayLike, task: str = "pose") -> NDArray[np.float64]: ...
    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike, task: str = "pose") -> NDArray[np.float64]: ...
    def task_vector(self, q: ArrayLike, task: str = "pose") -> NDArray[np.float64]:
        """x(q) in the task's rows (m,): planar (x, y, phi) rows; spatial position, then the
        rotation vector log(R) of the tip."""
    def task_error(self, q: ArrayLike, x_d: ArrayLike, task: str = "pose") -> NDArray[np.float64]:
        """x(q) ⊖ x_d (m,), what the controllers feed back: x − x_d, and log(R(q) R_dᵀ) in the
        orientation rows (continuous where R and R_d are close, also across a half turn)."""
    def task_error_jacobian(self, q: ArrayLike, x_d: ArrayLike, task: str = "pose") -> NDArray[np.float64]:
        """∂(x(q) ⊖ x_d)/∂q (m, n): J, its orientation rows through the inverse left Jacobian
        of SO(3) at the error."""
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]: ...
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]: ...
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float: ...
    def potential_energy(self, q: ArrayLike) -> float: ...
    def jacobians(self, Q: ArrayLike, task: str = "pose") -> NDArray[np.float64]: ...
    def mass_matrices(self, Q: ArrayLike) -> NDArray[np.float64]: ...
    def inverse_mass_matrices(self, Q: ArrayLike) -> NDArray[np.float64]: ...
    def sample_configurations(
        self,
        count: int,
        task: str = "xyz",
        threshold: float = 0.05,
        bounds: ArrayLike | None = None,
        region: ArrayLike | None = None,
        seed: int = 0,
        max_draws: int | None = None,
    ) -> NDArray[np.float64]: ...

@final
class PlanarChain:
    def __new__(
        cls,
        lengths: ArrayLike,
        masses: ArrayLike | None = None,
        com: ArrayLike | None = None,
        inertia: ArrayLike | None = None,
        gravity: float = 9.81,
    ) -> PlanarChain: ...
    @staticmethod
    def from_urdf(path: str | PathLike[str], tip: str | None = None, gravity: float = 9.81) -> PlanarChain: ...
    @staticmethod
    def from_urdf_string(text: str, tip: str | None = None, gravity: float = 9.81) -> PlanarChain: ...
    @property
    def dof(self) -> int: ...
    @property
    def lengths(self) -> NDArray[np.float64]: ...
    @property
    def masses(self) -> NDArray[np.float64]: ...
    @property
    def com(self) -> NDArray[np.float64]: ...
    @property
    def inertia(self) -> NDArray[np.float64]: ...
    @property
    def gravity(self) -> float: ...
    @property
    def joint_names(self) -> list[str]: ...
    def forward_kinematics(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def joint_positions(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian(self, q: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def min_singular_value(self, q: ArrayLike, task: str = "xy") -> float: ...
    def task_vector(self, q: ArrayLike, task: str = "xy") -> NDArray[np.float64]:
        """x(q) in the task's rows (m,): planar (x, y, phi) rows; spatial position, then the
        rotation vector log(R) of the tip."""
    def task_error(self, q: ArrayLike, x_d: ArrayLike, task: str = "xy") -> NDArray[np.float64]:
        """x(q) ⊖ x_d (m,), what the controllers feed back: x − x_d, and log(R(q) R_dᵀ) in the
        orientation rows (continuous where R and R_d are close, also across a half turn)."""
    def task_error_jacobian(self, q: ArrayLike, x_d: ArrayLike, task: str = "xy") -> NDArray[np.float64]:
        """∂(x(q) ⊖ x_d)/∂q (m, n): J, its orientation rows through the inverse left Jacobian
        of SO(3) at the error."""
    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def gravity_torques(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]: ...
    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> NDArray[np.float64]: ...
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike) -> float: ...
    def potential_energy(self, q: ArrayLike) -> float: ...
    def jacobians(self, Q: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def mass_matrices(self, Q: ArrayLike) -> NDArray[np.float64]: ...
    def inverse_mass_matrices(self, Q: ArrayLike) -> NDArray[np.float64]: ...
    def min_singular_values(self, Q: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def sample_configurations(
        self,
        count: int,
        task: str = "xy",
        threshold: float = 0.2,
        bounds: ArrayLike | None = None,
        region: ArrayLike | None = None,
        seed: int = 0,
        max_draws: int | None = None,
    ) -> NDArray[np.float64]: ...

@final
class Coordinates:
    @staticmethod
    def load(path: str | PathLike[str], precision: str = "f64") -> Coordinates: ...
    @staticmethod
    def from_bytes(data: bytes, precision: str = "f64", path: str | None = None) -> Coordinates: ...
    @staticmethod
    def analytic(
        name: str, chain: PlanarChain | SpatialChain, joints: Sequence[int] | None = None, task: str | None = None
    ) -> Coordinates:
        """``joints`` are joint numbers 1..n (``[3]`` is ξ = q₃), as a scenario's ``joints``."""
    @property
    def kind(self) -> str: ...
    @property
    def precision(self) -> str: ...
    @property
    def dof(self) -> int: ...
    @property
    def dim(self) -> int: ...
    @property
    def task(self) -> str | None: ...
    @property
    def metric(self) -> str | None: ...
    @property
    def metadata(self) -> dict[str, Any] | None: ...
    def chain(self) -> PlanarChain | SpatialChain: ...
    def phi(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian_dot_times(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]: ...
    def phis(self, Q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobians(self, Q: ArrayLike) -> NDArray[np.float64]: ...

@final
class Controller:
    def __new__(
        cls,
        name: str,
        chain: PlanarChain | SpatialChain,
        coords: Coordinates | None = None,
        task: str | None = None,
        *,
        # <parameters> generated from the declarations (osmc.controller_parameters());
        # regenerate: OSMC_BLESS=1 cargo test -p osmc-core --test suite control_params
        stiffness: _Gain | None = None,
        stiffness_x: _Gain | None = None,
        stiffness_xi: _Gain | None = None,
        damping_ratio: _Gain | None = None,
        singular_threshold: float | None = None,
        compensate_velocity: bool | None = None,
        saturate: str | None = None,
        damping_design: str | None = None,
        feedforward_velocity: str | None = None,
        joints: Sequence[int] | None = None,
        joint_stiffness: _Gain | None = None,
        joint_damping: _Gain | None = None,
        joint_gains_at: _Gain | None = None,
        joint_limit_stiffness: float | None = None,
        joint_limit_margin: float | None = None,
        correction_gain: float | None = None,
        xi_gain: float | None = None,
        projection: str | None = None,
        # </parameters>
    ) -> Controller: ...
    @property
    def name(self) -> str: ...
    @property
    def command_kind(self) -> str: ...
    @property
    def setpoint_dim(self) -> int: ...
    def step(
        self, q: ArrayLike, qd: ArrayLike, pos: ArrayLike, vel: ArrayLike | None = None, acc: ArrayLike | None = None
    ) -> _Log: ...

def controllers() -> list[str]: ...
def controller_parameters(name: str | None = None) -> list[dict[str, Any]]: ...
def task_accelerations(
    chain: PlanarChain | SpatialChain, q: ArrayLike, qd: ArrayLike, u_self: ArrayLike, task: str = "xy", kinematic: bool = False
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def sigma_min(a: ArrayLike) -> float: ...
def integrability(
    chain: PlanarChain | SpatialChain,
    task: str,
    metric: str = "inverse_mass",
    samples: int = 100,
    seed: int = 1,
    bounds: ArrayLike | None = None,
    threshold: float = 1e-3,
    configurations: ArrayLike | None = None,
) -> dict[str, Any]: ...
def nullspace_joint_impedance(
    chain: PlanarChain | SpatialChain, q0: ArrayLike, joints: Sequence[int], stiffness: ArrayLike, damping_ratio: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """K₀, D₀ (n each) for joint-subset coordinates on ``joints`` (joint numbers 1..n)."""

@final
class AugmentedImpedance:
    def __new__(
        cls,
        chain: PlanarChain | SpatialChain,
        coords: Coordinates,
        stiffness: _Gain,
        damping_ratio: _Gain | None = None,
        task: str | None = None,
        singular_threshold: float = 1e-06,
        damping_design: str = "augmented",
    ) -> AugmentedImpedance: ...
    def torque(self, q: ArrayLike, qd: ArrayLike, x_d: ArrayLike, xi_d: ArrayLike) -> _Log: ...
    def step(self, q: ArrayLike, qd: ArrayLike, x_d: ArrayLike, xi_d: ArrayLike) -> _Log: ...

@final
class FeedforwardController:
    def __new__(
        cls,
        chain: PlanarChain | SpatialChain,
        coords: Coordinates,
        stiffness: _Gain,
        damping_ratio: _Gain | None = None,
        task: str | None = None,
        singular_threshold: float = 1e-06,
    ) -> FeedforwardController: ...
    def torque(
        self, q: ArrayLike, qd: ArrayLike, xa_d: ArrayLike, xa_d_dot: ArrayLike, xa_d_ddot: ArrayLike
    ) -> _Log: ...

@final
class Prefilter:
    def __new__(
        cls,
        x0: ArrayLike,
        omega0: float = 6.283185307179586,
        zeta: float = 0.7,
        chain: PlanarChain | SpatialChain | None = None,
        task: str | None = None,
    ) -> Prefilter: ...
    @property
    def position(self) -> NDArray[np.float64]: ...
    @property
    def velocity(self) -> NDArray[np.float64]: ...
    def desired(self, target: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    def step(
        self, target: ArrayLike, dt: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...

@final
class KinematicController:
    def __new__(
        cls, chain: PlanarChain | SpatialChain, coords: Coordinates, stiffness: _Gain, task: str | None = None
    ) -> KinematicController: ...
    def velocity(self, q: ArrayLike, x_d: ArrayLike, xi_d: ArrayLike) -> _Log: ...
    def step(self, q: ArrayLike, x_d: ArrayLike, xi_d: ArrayLike) -> _Log: ...
    def linearisation(self, q: ArrayLike) -> NDArray[np.float64]: ...

@final
class TaskImpedance:
    def __new__(
        cls,
        chain: PlanarChain | SpatialChain,
        task: str,
        stiffness: _Gain,
        damping_ratio: _Gain | None = None,
        singular_threshold: float = 1e-06,
    ) -> TaskImpedance: ...
    def torque(self, q: ArrayLike, qd: ArrayLike, x_d: ArrayLike, x_d_dot: ArrayLike) -> _Log: ...

@final
class NullspaceImpedance:
    def __new__(
        cls,
        chain: PlanarChain | SpatialChain,
        task: str,
        stiffness: _Gain,
        joint_stiffness: _Gain,
        joint_damping: _Gain,
        damping_ratio: _Gain | None = None,
        singular_threshold: float = 1e-06,
    ) -> NullspaceImpedance: ...
    def torque(self, q: ArrayLike, qd: ArrayLike, x_d: ArrayLike, x_d_dot: ArrayLike, q_d: ArrayLike) -> _Log: ...

@final
class PseudoInverseResolver:
    def __new__(
        cls, chain: PlanarChain | SpatialChain, task: str = "xy", singular_threshold: float = 1e-06
    ) -> PseudoInverseResolver: ...
    def delta(self, q: ArrayLike, dx: ArrayLike) -> _Log: ...
    def toward(self, q: ArrayLike, x_target: ArrayLike) -> _Log: ...

@final
class AugmentedResolver:
    def __new__(
        cls,
        chain: PlanarChain | SpatialChain,
        coords: Coordinates,
        xi_gain: float = 0.0,
        task: str | None = None,
        singular_threshold: float = 1e-06,
    ) -> AugmentedResolver: ...
    def delta(self, q: ArrayLike, dx: ArrayLike, xi_ref: ArrayLike) -> _Log: ...
    def toward(self, q: ArrayLike, x_target: ArrayLike, xi_ref: ArrayLike) -> _Log: ...

def simulate(
    scenario: str | PathLike[str],
    model: str | PathLike[str] | None = None,
    out: str | PathLike[str] | None = None,
    duration: float | None = None,
) -> dict[str, Any]: ...
def coupling_per_rad(metrics: Mapping[str, Any] | Sequence[Mapping[str, Any]]) -> float | None:
    """Max over the ``self_only`` phases of ``peak_task_deviation / joint_travel`` (phases whose
    joints travelled at most ``COUPLING_MIN_TRAVEL_RAD`` skipped); None when no phase counts."""
def simulate_many(
    scenario: str | PathLike[str],
    q0: ArrayLike | None = None,
    samples: int = 100,
    spread: float = 0.3,
    seed: int = 0,
    jobs: int = 0,
    model: str | PathLike[str] | None = None,
    duration: float | None = None,
) -> dict[str, Any]: ...
