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
    """Serialized FileDescriptorSet of a message's .proto file (the MCAP protobuf schema)."""
    fds = descriptor_pb2.FileDescriptorSet()
    msg_cls.DESCRIPTOR.file.CopyToProto(fds.file.add())
    return fds.SerializeToString()
