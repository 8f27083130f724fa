"""Protobuf messages of every zenoh payload and MCAP channel (generated from proto/ by
proto/generate.py; do not edit the *_pb2 modules by hand)."""

import enum

from google.protobuf import descriptor_pb2

from .actuator_command_pb2 import CommandMode as _CommandModeWrapper
from .actuator_command_pb2 import ActuatorCommand
from .controller_status_pb2 import ControllerStatus
from .environment_loads_pb2 import EnvironmentLoads
from .plant_tick_pb2 import PlantTick
from .sim_clock_pb2 import Pacing as _PacingWrapper
from .sim_clock_pb2 import SimClock
from .vessel_state_pb2 import VesselState


def _int_enum(wrapper) -> type[enum.IntEnum]:
    """A protobuf enum as an IntEnum of the same names and numbers, read from its descriptor (so it
    cannot drift from the .proto). The loop and the plant read these constants every tick, and
    protobuf's EnumTypeWrapper resolves each attribute through __getattr__: 1.2-2.2 us a lookup
    here, against 0.1-0.2 us for an IntEnum member. A message field takes either (an int)."""
    return enum.IntEnum(wrapper.DESCRIPTOR.name, [(v.name, v.number) for v in wrapper.DESCRIPTOR.values],
                        module=__name__)


CommandMode = _int_enum(_CommandModeWrapper)
Pacing = _int_enum(_PacingWrapper)

SCHEMA_VERSION = 1  # usv.v1; bump on an incompatible change of any payload

__all__ = [
    "ActuatorCommand", "CommandMode", "ControllerStatus", "EnvironmentLoads", "PlantTick", "Pacing",
    "SimClock", "VesselState", "SCHEMA_VERSION", "file_descriptor_set",
]


def file_descriptor_set(msg_cls) -> bytes:
    """Serialized FileDescriptorSet of a message's .proto file and every file it imports,
    dependencies first (the MCAP protobuf schema; Foxglove's schemas import others)."""
    fds = descriptor_pb2.FileDescriptorSet()
    done: set[str] = set()

    def add(f) -> None:
        if f.name in done:
            return
        done.add(f.name)
        for dep in f.dependencies:
            add(dep)
        f.CopyToProto(fds.file.add())

    add(msg_cls.DESCRIPTOR.file)
    return fds.SerializeToString()
