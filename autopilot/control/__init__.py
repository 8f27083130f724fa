"""The paper's formation control law as pure objects (numpy/math only; no I/O, no clocks)."""

from .controller import Command, ControllerStatus, Disturbance, FormationController, NO_DISTURBANCE
from .geometry import FormationErrors, Geometry, VesselState, formation_errors, slot_position, wrap_pi
from .params import (
    PARAM_TABLE,
    ControllerParams,
    DynamicLaw,
    FeedForward,
    ParamError,
    ParamSpec,
    ShuntDisc,
    SwitchFn,
    VirtualLaw,
    YawMode,
)

__all__ = [
    "Command", "ControllerStatus", "Disturbance", "FormationController", "NO_DISTURBANCE",
    "FormationErrors", "Geometry", "VesselState", "formation_errors", "slot_position", "wrap_pi",
    "PARAM_TABLE", "ControllerParams", "DynamicLaw", "FeedForward", "ParamError", "ParamSpec", "ShuntDisc",
    "SwitchFn", "VirtualLaw", "YawMode",
]
