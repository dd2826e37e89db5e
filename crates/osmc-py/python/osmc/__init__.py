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
    Coordinates,
    OsmcError,
    OsmcFileError,
    OsmcNumericalError,
    OsmcSamplingError,
    OsmcValueError,
    PlanarChain,
    __version__,
)

__all__ = [
    "Coordinates",
    "OsmcError",
    "OsmcFileError",
    "OsmcNumericalError",
    "OsmcSamplingError",
    "OsmcValueError",
    "PlanarChain",
    "__version__",
]
