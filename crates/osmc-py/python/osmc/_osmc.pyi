"""Type stubs of the compiled module ``osmc._osmc`` (checked by ``python -m mypy.stubtest``)."""

from os import PathLike

import numpy as np
from numpy.typing import ArrayLike, NDArray
from typing_extensions import final

__all__ = [
    "OsmcError",
    "OsmcFileError",
    "OsmcNumericalError",
    "OsmcSamplingError",
    "OsmcValueError",
    "PlanarChain",
    "__version__",
]

__version__: str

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
    def fk(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def joint_positions(self, q: ArrayLike) -> NDArray[np.float64]: ...
    def jacobian(self, q: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike, task: str = "xy") -> NDArray[np.float64]: ...
    def min_singular_value(self, q: ArrayLike, task: str = "xy") -> float: ...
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
