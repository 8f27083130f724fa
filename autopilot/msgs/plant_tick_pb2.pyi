from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class PlantTick(_message.Message):
    __slots__ = ("schema_version", "stamp_ns", "tick", "wall_ns", "lateness_ns", "compute_ns", "waited_ns", "commands_fresh", "commands_stale", "lockstep_timeouts", "rejected_total")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    WALL_NS_FIELD_NUMBER: _ClassVar[int]
    LATENESS_NS_FIELD_NUMBER: _ClassVar[int]
    COMPUTE_NS_FIELD_NUMBER: _ClassVar[int]
    WAITED_NS_FIELD_NUMBER: _ClassVar[int]
    COMMANDS_FRESH_FIELD_NUMBER: _ClassVar[int]
    COMMANDS_STALE_FIELD_NUMBER: _ClassVar[int]
    LOCKSTEP_TIMEOUTS_FIELD_NUMBER: _ClassVar[int]
    REJECTED_TOTAL_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    stamp_ns: int
    tick: int
    wall_ns: int
    lateness_ns: int
    compute_ns: int
    waited_ns: int
    commands_fresh: int
    commands_stale: int
    lockstep_timeouts: int
    rejected_total: int
    def __init__(self, schema_version: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., tick: _Optional[int] = ..., wall_ns: _Optional[int] = ..., lateness_ns: _Optional[int] = ..., compute_ns: _Optional[int] = ..., waited_ns: _Optional[int] = ..., commands_fresh: _Optional[int] = ..., commands_stale: _Optional[int] = ..., lockstep_timeouts: _Optional[int] = ..., rejected_total: _Optional[int] = ...) -> None: ...
