"""tailload: the loading a continuum robotic tail exerts on the robot that carries it.

The numerical core follows Rone & Ben-Tzvi, ASME IDETC 2014 (DETC2014-34678), with
the conventions of ``MODEL.md``. See ``docs/conventions.md`` for frames, signs and
array shapes.
"""

from tailload.kinematics import Kinematics, compute_kinematics
from tailload.loading import (
    BaseLoading,
    InternalLoading,
    QuadratureOptions,
    Wrench,
    base_loading,
    internal_loading,
)
from tailload.tail import Body, Segment, Tail
from tailload.trajectory import (
    CurvatureState,
    FunctionTrajectory,
    Trajectory,
    WaypointTrajectory,
)

__version__ = "0.1.0"

__all__ = [
    "Body",
    "BaseLoading",
    "CurvatureState",
    "FunctionTrajectory",
    "InternalLoading",
    "Kinematics",
    "QuadratureOptions",
    "Segment",
    "Tail",
    "Trajectory",
    "WaypointTrajectory",
    "Wrench",
    "base_loading",
    "compute_kinematics",
    "internal_loading",
    "__version__",
]
