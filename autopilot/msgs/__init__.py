"""Protobuf messages of every zenoh payload and MCAP channel (generated from proto/ by
proto/generate.py; do not edit the *_pb2 modules by hand)."""

from google.protobuf import descriptor_pb2

from .actuator_command_pb2 import ActuatorCommand, CommandMode
from .controller_status_pb2 import ControllerStatus
from .environment_loads_pb2 import EnvironmentLoads
from .plant_tick_pb2 import PlantTick
from .sim_clock_pb2 import Pacing, SimClock
from .vessel_state_pb2 import VesselState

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
