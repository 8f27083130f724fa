from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from typing import ClassVar as _ClassVar, Optional as _Optional

DESCRIPTOR: _descriptor.FileDescriptor

class ControllerStatus(_message.Message):
    __slots__ = ("schema_version", "vessel_id", "stamp_ns", "seq", "e_x_m", "e_y_m", "e_psi_rad", "dist_m", "angle_rad", "v_x", "v_y", "v_psi", "gamma_u_ms", "gamma_v_ms", "gamma_r_rads", "s_surge", "s_yaw", "r_ref_rads", "tau_u_n", "tau_r_nm", "sat_u", "sat_r", "fault", "tick", "deadline_ns", "lateness_ns", "compute_ns", "leader_age_ns", "state_age_ns", "tau_u_unsat_n", "tau_r_unsat_nm", "mode", "failsafe", "overruns")
    SCHEMA_VERSION_FIELD_NUMBER: _ClassVar[int]
    VESSEL_ID_FIELD_NUMBER: _ClassVar[int]
    STAMP_NS_FIELD_NUMBER: _ClassVar[int]
    SEQ_FIELD_NUMBER: _ClassVar[int]
    E_X_M_FIELD_NUMBER: _ClassVar[int]
    E_Y_M_FIELD_NUMBER: _ClassVar[int]
    E_PSI_RAD_FIELD_NUMBER: _ClassVar[int]
    DIST_M_FIELD_NUMBER: _ClassVar[int]
    ANGLE_RAD_FIELD_NUMBER: _ClassVar[int]
    V_X_FIELD_NUMBER: _ClassVar[int]
    V_Y_FIELD_NUMBER: _ClassVar[int]
    V_PSI_FIELD_NUMBER: _ClassVar[int]
    GAMMA_U_MS_FIELD_NUMBER: _ClassVar[int]
    GAMMA_V_MS_FIELD_NUMBER: _ClassVar[int]
    GAMMA_R_RADS_FIELD_NUMBER: _ClassVar[int]
    S_SURGE_FIELD_NUMBER: _ClassVar[int]
    S_YAW_FIELD_NUMBER: _ClassVar[int]
    R_REF_RADS_FIELD_NUMBER: _ClassVar[int]
    TAU_U_N_FIELD_NUMBER: _ClassVar[int]
    TAU_R_NM_FIELD_NUMBER: _ClassVar[int]
    SAT_U_FIELD_NUMBER: _ClassVar[int]
    SAT_R_FIELD_NUMBER: _ClassVar[int]
    FAULT_FIELD_NUMBER: _ClassVar[int]
    TICK_FIELD_NUMBER: _ClassVar[int]
    DEADLINE_NS_FIELD_NUMBER: _ClassVar[int]
    LATENESS_NS_FIELD_NUMBER: _ClassVar[int]
    COMPUTE_NS_FIELD_NUMBER: _ClassVar[int]
    LEADER_AGE_NS_FIELD_NUMBER: _ClassVar[int]
    STATE_AGE_NS_FIELD_NUMBER: _ClassVar[int]
    TAU_U_UNSAT_N_FIELD_NUMBER: _ClassVar[int]
    TAU_R_UNSAT_NM_FIELD_NUMBER: _ClassVar[int]
    MODE_FIELD_NUMBER: _ClassVar[int]
    FAILSAFE_FIELD_NUMBER: _ClassVar[int]
    OVERRUNS_FIELD_NUMBER: _ClassVar[int]
    schema_version: int
    vessel_id: int
    stamp_ns: int
    seq: int
    e_x_m: float
    e_y_m: float
    e_psi_rad: float
    dist_m: float
    angle_rad: float
    v_x: float
    v_y: float
    v_psi: float
    gamma_u_ms: float
    gamma_v_ms: float
    gamma_r_rads: float
    s_surge: float
    s_yaw: float
    r_ref_rads: float
    tau_u_n: float
    tau_r_nm: float
    sat_u: bool
    sat_r: bool
    fault: bool
    tick: int
    deadline_ns: int
    lateness_ns: int
    compute_ns: int
    leader_age_ns: int
    state_age_ns: int
    tau_u_unsat_n: float
    tau_r_unsat_nm: float
    mode: int
    failsafe: bool
    overruns: int
    def __init__(self, schema_version: _Optional[int] = ..., vessel_id: _Optional[int] = ..., stamp_ns: _Optional[int] = ..., seq: _Optional[int] = ..., e_x_m: _Optional[float] = ..., e_y_m: _Optional[float] = ..., e_psi_rad: _Optional[float] = ..., dist_m: _Optional[float] = ..., angle_rad: _Optional[float] = ..., v_x: _Optional[float] = ..., v_y: _Optional[float] = ..., v_psi: _Optional[float] = ..., gamma_u_ms: _Optional[float] = ..., gamma_v_ms: _Optional[float] = ..., gamma_r_rads: _Optional[float] = ..., s_surge: _Optional[float] = ..., s_yaw: _Optional[float] = ..., r_ref_rads: _Optional[float] = ..., tau_u_n: _Optional[float] = ..., tau_r_nm: _Optional[float] = ..., sat_u: _Optional[bool] = ..., sat_r: _Optional[bool] = ..., fault: _Optional[bool] = ..., tick: _Optional[int] = ..., deadline_ns: _Optional[int] = ..., lateness_ns: _Optional[int] = ..., compute_ns: _Optional[int] = ..., leader_age_ns: _Optional[int] = ..., state_age_ns: _Optional[int] = ..., tau_u_unsat_n: _Optional[float] = ..., tau_r_unsat_nm: _Optional[float] = ..., mode: _Optional[int] = ..., failsafe: _Optional[bool] = ..., overruns: _Optional[int] = ...) -> None: ...
