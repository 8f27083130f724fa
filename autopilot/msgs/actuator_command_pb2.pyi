from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class CommandMode(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    COMMAND_MODE_UNSPECIFIED: _ClassVar[CommandMode]
    COMMAND_MODE_FORMATION: _ClassVar[CommandMode]
    COMMAND_MODE_HOLD: _ClassVar[CommandMode]
    COMMAND_MODE_MANUAL: _ClassVar[CommandMode]
    COMMAND_MODE_STOP: _ClassVar[CommandMode]
COMMAND_MODE_UNSPECIFIED: CommandMode
COMMAND_MODE_FORMATION: CommandMode
COMMAND_MODE_HOLD: CommandMode
COMMAND_MODE_MANUAL: CommandMode
COMMAND_MODE_STOP: CommandMode

class ActuatorCommand(_message.Message):
    __slots__ = ("schema_version", "vessel_id", "stamp_ns", "seq", "state_tick", "tau_u_n", "tau_r_nm", "mode", "epoch")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    VESSEL_ID_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    STATE_TICK_FIELD_NUMBER: _ClassVar[int]
    TAU_U_N_FIELD_NUMBER: _ClassVar[int]
    TAU_R_NM_FIELD_NUMBER: _ClassVar[int]
    MODE_FIELD_NUMBER: _ClassVar[int]
    EPOCH_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    vessel_id: int
    stamp_ns: int
    seq: int
    state_tick: int
    tau_u_n: float
    tau_r_nm: float
    mode: CommandMode
    epoch: int
    def __init__(self, schema_version: _Optional[int] = ..., vessel_id: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., seq: _Optional[int] = ..., state_tick: _Optional[int] = ..., tau_u_n: _Optional[float] = ..., tau_r_nm: _Optional[float] = ..., mode: _Optional[_Union[CommandMode, str]] = ..., epoch: _Optional[int] = ...) -> None: ...
