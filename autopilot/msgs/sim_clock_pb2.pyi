from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class Pacing(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    PACING_UNSPECIFIED: _ClassVar[Pacing]
    PACING_REALTIME: _ClassVar[Pacing]
    PACING_LOCKSTEP: _ClassVar[Pacing]
PACING_UNSPECIFIED: Pacing
PACING_REALTIME: Pacing
PACING_LOCKSTEP: Pacing

class SimClock(_message.Message):
    __slots__ = ("schema_version", "stamp_ns", "tick", "physics_step_ns", "pacing", "speedup")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    PHYSICS_STEP_NS_FIELD_NUMBER: _ClassVar[int]
    PACING_FIELD_NUMBER: _ClassVar[int]
    SPEEDUP_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    stamp_ns: int
    tick: int
    physics_step_ns: int
    pacing: Pacing
    speedup: float
    def __init__(self, schema_version: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., tick: _Optional[int] = ..., physics_step_ns: _Optional[int] = ..., pacing: _Optional[_Union[Pacing, str]] = ..., speedup: _Optional[float] = ...) -> None: ...
