"""The controller's parameters: one validated table.

Every gain, option and disputed sign of the formation controller is a row here: a name
(<= 16 characters, so it can become a MAVLink parameter unchanged), a type, a default, a unit,
an inclusive range and a description. Scenario files use the lower-case name as the TOML key.

Options the paper leaves open, and signs it prints inconsistently (see CONTROL_LAW.md), are
named enum/sign rows with a documented default, never a hidden constant.

    params = ControllerParams.from_mapping({"k1": 3.0, "virtual": "bioinspired"})
    params.k1            -> 3.0
    params.virtual       -> VirtualLaw.BIOINSPIRED

Bad values raise ``ParamError`` naming the parameter, the value and the allowed range.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

INF = math.inf


class VirtualLaw(enum.IntEnum):
    """Outer-loop virtual velocity law."""

    BIOINSPIRED = 0  # eq. (17): shunting outputs V replace the raw errors
    BACKSTEPPING = 1  # eq. (12): raw errors


class DynamicLaw(enum.IntEnum):
    """Inner-loop (dynamic) controller."""

    SMC = 0  # eqs. (18)-(30)
    BACKSTEPPING = 1  # eqs. (31)-(32)


class YawMode(enum.IntEnum):
    """How the yaw torque channel is designed.

    PRINTED: SMC -> sway surface (23)-(30) steered through yaw torque; BACKSTEPPING -> (32)
             with r_alpha = r_d of (12)/(17) (heading only).
    CP_RATE: the practical design. A yaw-rate reference from the lateral row at the control
             point, r_ref = r_F + (Gamma_v - v_F)/d  (solves v_F + d r_F = Gamma_v + d r_F),
             bounded by YR_MAX, tracked by a yaw-rate sliding loop (SMC) or by (32) with
             r_alpha = r_ref (BACKSTEPPING).
    """

    PRINTED = 0
    CP_RATE = 1


class FeedForward(enum.IntEnum):
    """Which heading error rotates the leader-velocity feed-forward of (17).

    PRINTED:  as (17) prints: V_psi in the cos/sin of the leader's velocity and in the lever term
              of Gamma_v, e_psi in the lever term of Gamma_u.
    GEOMETRY: e_psi in every feed-forward term, as the kinematics (9) require. At the slot the
              feedback terms k V_x, k V_y vanish, so Gamma must equal the slot's own velocity in the
              follower frame, which is the leader's velocity rotated by the *actual* heading error.
              On a turn the hull crabs (e_psi != 0 at the slot) while V_psi is a shunted copy
              of e_psi (|V_psi| < |e_psi|): PRINTED then leaves a steady offset (0.24 m on the
              paper circle), GEOMETRY none.
    """

    PRINTED = 0
    GEOMETRY = 1


class SwitchFn(enum.IntEnum):
    """Switching function of the sliding-mode reaching terms (21), (29)."""

    SGN = 0  # as printed: sgn(s)
    SAT = 1  # boundary layer: sat(s / phi)


class ShuntDisc(enum.IntEnum):
    """Discretisation of the shunting model (14) over one control period."""

    # Exact solution for an error held constant over the period (zero-order hold). With e fixed,
    # (14) is linear in V: dV/dt = -(A + f + g) V + (B f - D g), so
    # V(t+T) = V_inf + (V - V_inf) exp(-(A + f + g) T), V_inf = (B f - D g) / (A + f + g).
    # A convex combination of two points of [-D, B]: stays in [-D, B] for any T.
    EXACT = 0
    # Forward Euler, then clipped to [-D, B] (the clip is needed once T (A + |e|) > 1).
    EULER = 1


class ParamError(ValueError):
    """A parameter value is unknown, of the wrong type, NaN or out of range."""


@dataclass(frozen=True)
class ParamSpec:
    name: str  # upper case, <= 16 chars (MAVLink param_id)
    kind: type  # float, int, or an IntEnum subclass
    default: Any
    unit: str
    lo: float
    hi: float
    description: str

    @property
    def key(self) -> str:
        """The scenario-file (TOML) key."""
        return self.name.lower()

    def coerce(self, value: Any) -> Any:
        """Validate one value; return it in the row's type or raise ParamError."""
        name = self.name
        if isinstance(self.kind, type) and issubclass(self.kind, enum.IntEnum):
            enum_t = self.kind
            if isinstance(value, enum_t):
                return value
            if isinstance(value, str):
                try:
                    return enum_t[value.strip().upper().replace("-", "_")]
                except KeyError:
                    pass
            elif isinstance(value, (int, float)) and not isinstance(value, bool):
                if float(value).is_integer() and int(value) in {m.value for m in enum_t}:
                    return enum_t(int(value))
            choices = ", ".join(f"{m.name.lower()}={m.value}" for m in enum_t)
            raise ParamError(f"{name}: {value!r} is not one of {choices}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{name}: expected a number, got {value!r}")
        v = float(value)
        if math.isnan(v):
            raise ParamError(f"{name}: NaN is not allowed")
        if self.kind is int:
            if not v.is_integer():
                raise ParamError(f"{name}: expected an integer, got {value!r}")
            if not (self.lo <= v <= self.hi):
                raise ParamError(f"{name}: {value!r} out of range [{self.lo:g}, {self.hi:g}]")
            return int(v)
        if not (self.lo <= v <= self.hi):
            raise ParamError(
                f"{name}: {value!r} out of range [{self.lo:g}, {self.hi:g}] {self.unit}".rstrip()
            )
        return v


def _f(name, default, unit, lo, hi, description):
    return ParamSpec(name, float, default, unit, lo, hi, description)


def _e(name, enum_t, default, description):
    return ParamSpec(name, enum_t, default, "", min(enum_t), max(enum_t), description)


def _i(name, default, unit, lo, hi, description):
    return ParamSpec(name, int, default, unit, lo, hi, description)


# Defaults are the paper's straight-line gains (Sec. 5.1) and the law as printed; where the paper
# is silent the default is stated and justified in the description.
PARAM_TABLE: tuple[ParamSpec, ...] = (
    # --- structure -------------------------------------------------------------------------
    _e("VIRTUAL", VirtualLaw, VirtualLaw.BIOINSPIRED, "virtual velocity law: bioinspired (17) or backstepping (12)"),
    _e("DYNAMIC", DynamicLaw, DynamicLaw.SMC, "dynamic controller: smc (18)-(30) or backstepping (31)-(32)"),
    _e("YAW_MODE", YawMode, YawMode.PRINTED, "yaw channel: printed law, or cp_rate (yaw-rate reference from the control-point lateral row)"),
    _e("FF_MODE", FeedForward, FeedForward.PRINTED, "heading error in the leader-velocity feed-forward of (17): printed (V_psi) or geometry (e_psi, no bias on curves)"),
    _e("SW_FN", SwitchFn, SwitchFn.SGN, "switching function of (21),(29) and the yaw-rate loop: sgn (printed) or sat(s/phi)"),
    _e("SH_DISC", ShuntDisc, ShuntDisc.EXACT, "shunting discretisation: exact ZOH solution or forward Euler + clip"),
    # --- disputed signs (CONTROL_LAW.md, 'Signs') -------------------------------------------
    _i("VL_SIGN", 1, "", -1, 1, "sign of the v_L cos term in Gamma_v/v_d: +1 derived from (9), -1 as printed in (12),(17); 0 drops it"),
    _i("KV_SIGN", 1, "", -1, 1, "sign of k_v*dGamma_v inside the bracket of (28): +1 as printed, -1 consistent with (27)"),
    _i("SW2_SIGN", -1, "", -1, 1, "sign of the switching term (29): -1 as printed, +1 as the model derivation gives"),
    _i("DIST_FF", 1, "", 0, 1, "1: use the disturbance estimate input (du, dv, dr and dv/dt) as (20),(28) print; 0: assume zero"),
    # --- formation kinematics ---------------------------------------------------------------
    _f("CP_OFFSET_M", 5.0, "m", 0.1, 100.0, "d: control point P ahead of the centre of mass, eq. (2); unstated in the paper"),
    _f("K1", 3.0, "1/s", 0.0, 100.0, "k1: backstepping surge-error gain, eq. (12)"),
    _f("K2", 3.0, "1/s", 0.0, 100.0, "k2: backstepping sway-error gain, eq. (12)"),
    _f("K3", 3.0, "1/s", 0.0, 100.0, "k3: heading-error gain in r_d / Gamma_r, eqs. (12),(17)"),
    _f("K", 3.0, "1/s", 0.0, 100.0, "k: bioinspired gain on V_x, V_y, eq. (17) (used when K_PER_D = 0)"),
    _f("K_PER_D", 0.0, "1/(m.s)", 0.0, 10.0, "k scaled to the control-point offset: k = K_PER_D * CP_OFFSET_M when > 0 (keeps the yaw-rate loop gain k/d fixed as d changes); 0 = use K"),
    # --- shunting model (14)-(16) -----------------------------------------------------------
    _f("SH_A1", 4.0, "1/s", 0.0, 1000.0, "A1: passive decay of V_x, eq. (16)"),
    _f("SH_B1", 6.0, "m", 0.0, 1000.0, "B1: upper bound of V_x"),
    _f("SH_D1", 6.0, "m", 0.0, 1000.0, "D1: lower bound magnitude of V_x"),
    _f("SH_A2", 4.0, "1/s", 0.0, 1000.0, "A2: passive decay of V_y"),
    _f("SH_B2", 5.0, "m", 0.0, 1000.0, "B2: upper bound of V_y"),
    _f("SH_D2", 5.0, "m", 0.0, 1000.0, "D2: lower bound magnitude of V_y"),
    _f("SH_A3", 4.0, "1/s", 0.0, 1000.0, "A3: passive decay of V_psi"),
    _f("SH_B3", 5.0, "rad", 0.0, 1000.0, "B3: upper bound of V_psi"),
    _f("SH_D3", 5.0, "rad", 0.0, 1000.0, "D3: lower bound magnitude of V_psi"),
    # --- reference shaping (not in the paper; inf = as printed) ------------------------------
    _f("U_REF_MAX_MS", INF, "m/s", 0.0, INF, "upper clamp on the surge reference Gamma_u (inf: none)"),
    _f("U_REF_MIN_MS", -INF, "m/s", -INF, 0.0, "lower clamp on the surge reference Gamma_u (-inf: none)"),
    # --- derivative estimates ---------------------------------------------------------------
    _f("DERIV_TAU_S", 0.0, "s", 0.0, 10.0, "dirty-derivative time constant for dGamma/dt: tau s/(tau s + 1), backward Euler; 0 = backward difference"),
    # --- surge SMC (18)-(22) ----------------------------------------------------------------
    _f("SMC_LAM1", 1.0, "1/s", 0.0, 100.0, "lambda1: surge sliding surface, eq. (18)"),
    _f("SMC_ETA1", 150.0, "N", 0.0, 1e9, "eta1: surge switching gain, eq. (21)"),
    _f("SMC_PHI1", 0.1, "m/s", 1e-6, 100.0, "surge boundary-layer width (used when SW_FN = sat)"),
    # --- sway/yaw SMC (23)-(30) -------------------------------------------------------------
    _f("SMC_LAM2", 1.3, "1/s", 0.0, 100.0, "lambda2: sway sliding surface, eq. (23)"),
    _f("SMC_ETA2", 300.0, "m/s^2", 0.0, 1e9, "eta2: sway switching gain, eq. (29) (scaled by m22 m33/(m11 u_F))"),
    _f("SMC_PHI2", 0.1, "m/s^2", 1e-6, 100.0, "sway boundary-layer width (used when SW_FN = sat)"),
    _f("SMC_KV", 1.0, "1/s", 0.0, 100.0, "k_v: acceleration-error feedback, eq. (27); unstated in the paper"),
    _f("UF_MIN_MS", 0.5, "m/s", 0.01, 20.0, "floor on u_F in the 1/u_F terms of (28)-(29); unstated in the paper"),
    # --- backstepping dynamic controller (31)-(32) ------------------------------------------
    _f("BS_K6", 1.0, "1/s", 0.0, 100.0, "k6: surge-velocity gain, eq. (31); unstated in the paper"),
    _f("BS_K7", 1.0, "1/s", 0.0, 100.0, "k7: yaw-rate gain, eq. (32); unstated in the paper"),
    # --- practical yaw-rate loop (YAW_MODE = cp_rate) ---------------------------------------
    _f("YR_MAX", 0.3, "rad/s", 0.001, 10.0, "bound on the yaw-rate reference r_ref"),
    _f("YR_LAM", 1.0, "1/s", 0.0, 100.0, "yaw-rate sliding surface s_r = e_r + YR_LAM * int(e_r)"),
    _f("YR_ETA", 2e6, "N.m", 0.0, 1e12, "yaw-rate switching gain"),
    _f("YR_PHI", 0.02, "rad/s", 1e-6, 10.0, "yaw-rate boundary-layer width (used when SW_FN = sat)"),
    # --- the leader estimate (autopilot/leader_tracker.py, as leader_input.py feeds it) -----
    _f("LEAD_EXTRAP_S", 0.5, "s", 0.0, 10.0, "leader estimate: extrapolate the last fix at most this far (set above the leader's message period plus a loss burst)"),
    _f("LEAD_FADE_S", INF, "s", 0.0, INF, "leader estimate: beyond LEAD_EXTRAP_S its speed and turn rate fade as exp(-t/this) along the predicted arc (inf: dead reckoning until FS_LEAD_TMO_S; 0: stop at the horizon)"),
    _f("LEAD_LATENCY_S", 0.0, "s", 0.0, 5.0, "leader estimate: known link latency; a fix is taken as this much older than its arrival (real time)"),
    # --- onboard navigation filter (autopilot/navigation.py) --------------------------------
    _i("NAV_ENABLE", 0, "", 0, 1, "1: the controller gets the navigation filter's estimate, not the raw own-state fixes"),
    _f("NAV_POS_TAU_S", 1.0, "s", 0.0, 60.0, "navigation filter: position correction time constant (0: raw)"),
    _f("NAV_HDG_TAU_S", 2.0, "s", 0.0, 60.0, "navigation filter: heading correction time constant (0: raw)"),
    _f("NAV_VEL_TAU_S", 0.2, "s", 0.0, 60.0, "navigation filter: body-velocity smoothing time constant (0: raw)"),
    _f("NAV_RATE_TAU_S", 0.1, "s", 0.0, 60.0, "navigation filter: yaw-rate smoothing time constant (0: raw)"),
    _f("NAV_LATENCY_S", 0.0, "s", 0.0, 5.0, "navigation filter: age of the own-state fixes; the estimate is carried forward by it"),
    # --- thruster-lag compensation (derivative.LeadCompensator) -----------------------------
    _f("ACT_LAG_U_S", 0.0, "s", 0.0, 10.0, "assumed first-order lag of the surge thruster; > 0 puts the lead filter (T s+1)/(alpha T s+1) on tau_u"),
    _f("ACT_LAG_R_S", 0.0, "s", 0.0, 10.0, "assumed first-order lag of the yaw moment; > 0 puts the lead filter on tau_r"),
    _f("ACT_LEAD_ALPHA", 0.2, "", 0.05, 1.0, "lead filter: the compensated lag is alpha x the thruster's (1 = no lead)"),
    # --- actuator limits --------------------------------------------------------------------
    _f("TAU_U_MAX_N", INF, "N", 1.0, INF, "surge thrust limit |tau_u| (inf: unlimited, as the paper)"),
    _f("TAU_R_MAX_NM", INF, "N.m", 1.0, INF, "yaw moment limit |tau_r| (inf: unlimited, as the paper)"),
    # --- the controller's hull model (may differ from the plant) ----------------------------
    _f("MDL_M11", 120e3, "kg", 1.0, 1e9, "m11: surge mass incl. added mass"),
    _f("MDL_M22", 217.9e3, "kg", 1.0, 1e9, "m22: sway mass incl. added mass (paper Sec. 5)"),
    _f("MDL_M33", 636e5, "kg.m^2", 1.0, 1e12, "m33: yaw inertia incl. added inertia"),
    _f("MDL_D11", 215e2, "kg/s", 0.0, 1e9, "d11: linear surge damping"),
    _f("MDL_D22", 117e3, "kg/s", 0.0, 1e9, "d22: linear sway damping (paper Sec. 5)"),
    _f("MDL_D33", 802e4, "kg.m^2/s", 0.0, 1e12, "d33: linear yaw damping"),
)

PARAMS_BY_NAME: dict[str, ParamSpec] = {p.name: p for p in PARAM_TABLE}

assert all(len(p.name) <= 16 for p in PARAM_TABLE), "MAVLink param_id is 16 chars"
assert len(PARAMS_BY_NAME) == len(PARAM_TABLE), "duplicate parameter name"


def spec(name: str) -> ParamSpec:
    try:
        return PARAMS_BY_NAME[name.upper()]
    except KeyError:
        raise ParamError(f"unknown parameter {name!r}") from None


class ControllerParams:
    """An immutable, fully validated set of controller parameters (attribute per row)."""

    __slots__ = tuple(p.key for p in PARAM_TABLE)

    def __init__(self, **values: Any) -> None:
        unknown = [k for k in values if k.upper() not in PARAMS_BY_NAME]
        if unknown:
            raise ParamError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
        given = {k.upper(): v for k, v in values.items()}
        for p in PARAM_TABLE:
            object.__setattr__(self, p.key, p.coerce(given.get(p.name, p.default)))

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None = None) -> "ControllerParams":
        return cls(**dict(values or {}))

    def replace(self, **changes: Any) -> "ControllerParams":
        merged = self.as_dict()
        merged.update({k.lower(): v for k, v in changes.items()})
        return ControllerParams(**merged)

    def as_dict(self) -> dict[str, Any]:
        return {p.key: getattr(self, p.key) for p in PARAM_TABLE}

    def as_plain(self) -> dict[str, Any]:
        """JSON/TOML-friendly: enums by lower-case name."""
        out = {}
        for k, v in self.as_dict().items():
            out[k] = v.name.lower() if isinstance(v, enum.IntEnum) else v
        return out

    def __setattr__(self, key, value):
        raise AttributeError("ControllerParams is immutable; use replace()")

    def __eq__(self, other):
        return isinstance(other, ControllerParams) and self.as_dict() == other.as_dict()

    def __repr__(self) -> str:
        return f"ControllerParams({self.as_plain()})"


def markdown_table(rows: Iterable[ParamSpec] = PARAM_TABLE) -> str:
    """Docs generated from the table (README / report)."""
    lines = ["| name | type | default | unit | range | description |", "|---|---|---|---|---|---|"]
    for p in rows:
        kind = p.kind.__name__ if not issubclass(p.kind, enum.IntEnum) else "enum"
        default = p.default.name.lower() if isinstance(p.default, enum.IntEnum) else f"{p.default:g}"
        rng = (
            " / ".join(m.name.lower() for m in p.kind)
            if issubclass(p.kind, enum.IntEnum)
            else f"[{p.lo:g}, {p.hi:g}]"
        )
        lines.append(f"| `{p.name}` | {kind} | {default} | {p.unit} | {rng} | {p.description} |")
    return "\n".join(lines)
