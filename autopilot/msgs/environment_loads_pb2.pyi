from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class EnvironmentLoads(_message.Message):
    __slots__ = ("schema_version", "vessel_id", "stamp_ns", "d_u_n", "d_v_n", "d_r_nm")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    VESSEL_ID_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    D_U_N_FIELD_NUMBER: _ClassVar[int]
    D_V_N_FIELD_NUMBER: _ClassVar[int]
    D_R_NM_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    vessel_id: int
    stamp_ns: int
    d_u_n: float
    d_v_n: float
    d_r_nm: float
    def __init__(self, schema_version: _Optional[int] = ..., vessel_id: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., d_u_n: _Optional[float] = ..., d_v_n: _Optional[float] = ..., d_r_nm: _Optional[float] = ...) -> None: ...
