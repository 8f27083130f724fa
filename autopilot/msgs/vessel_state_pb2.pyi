from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class VesselState(_message.Message):
    __slots__ = ("schema_version", "vessel_id", "stamp_ns", "seq", "tick", "x_n_m", "y_e_m", "psi_rad", "u_ms", "v_ms", "r_rads", "lat_deg", "lon_deg", "kinematic")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    VESSEL_ID_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    X_N_M_FIELD_NUMBER: _ClassVar[int]
    Y_E_M_FIELD_NUMBER: _ClassVar[int]
    PSI_RAD_FIELD_NUMBER: _ClassVar[int]
    U_MS_FIELD_NUMBER: _ClassVar[int]
    V_MS_FIELD_NUMBER: _ClassVar[int]
    R_RADS_FIELD_NUMBER: _ClassVar[int]
    LAT_DEG_FIELD_NUMBER: _ClassVar[int]
    LON_DEG_FIELD_NUMBER: _ClassVar[int]
    KINEMATIC_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    vessel_id: int
    stamp_ns: int
    seq: int
    tick: int
    x_n_m: float
    y_e_m: float
    psi_rad: float
    u_ms: float
    v_ms: float
    r_rads: float
    lat_deg: float
    lon_deg: float
    kinematic: bool
    def __init__(self, schema_version: _Optional[int] = ..., vessel_id: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., seq: _Optional[int] = ..., tick: _Optional[int] = ..., x_n_m: _Optional[float] = ..., y_e_m: _Optional[float] = ..., psi_rad: _Optional[float] = ..., u_ms: _Optional[float] = ..., v_ms: _Optional[float] = ..., r_rads: _Optional[float] = ..., lat_deg: _Optional[float] = ..., lon_deg: _Optional[float] = ..., kinematic: _Optional[bool] = ...) -> None: ...
