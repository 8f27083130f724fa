"""The robustness envelope's cells: each impairment alone, and the two named combined cases.

A cell is a list of ``--set`` overrides on the practical preset: the impairment (the plant side)
and what a team would configure onboard for it (the autopilot side: lag compensation set to the
thruster's known lag, the navigation filter for GNSS-grade sensing, with NAV_POS_TAU_S = 4 s:
navigation.py's tuning note). ``sigma_m`` is the cell's position noise, for the success bound
max(0.5 m, 3 sigma).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Cell:
    name: str
    description: str
    sets: tuple[str, ...]
    sigma_m: float = 0.0


def _own(sigma_m, hdg_deg, r_sigma, v_sigma, latency_s, walk=0.0, nav=False):
    s = ["impairments.own_state.enabled=true", f"impairments.own_state.position_sigma_m={sigma_m}",
         f"impairments.own_state.heading_sigma_rad={math.radians(hdg_deg):.6g}",
         f"impairments.own_state.yaw_rate_sigma_rads={r_sigma}", f"impairments.own_state.velocity_sigma_ms={v_sigma}",
         f"impairments.own_state.latency_s={latency_s}", f"impairments.own_state.position_walk_m_sqrt_s={walk}"]
    if nav:  # the filter tuned for the grade: a 4 s position correction (1 s default) against 1 m noise
        s += ["controller.nav_enable=1", f"controller.nav_latency_s={latency_s}", "controller.nav_pos_tau_s=4"]
    return s


def _link(rate_hz, loss, latency_s):
    """The link, and onboard: its latency known (LEAD_LATENCY_S), extrapolation over 6 periods
    (a Gilbert-Elliott burst of 5+ losses is not rare at 20 %), and past that horizon the default
    LEAD_FADE_S = inf: dead reckoning on (longer bursts happen: at 2 Hz a follower's 80 s has 6+
    lost messages in a row in 32 of the 50 seeded runs, 10+ in 6, up to 13; frozen at the horizon
    they were the link-gnss failures)."""
    return ["impairments.leader_link.enabled=true", f"impairments.leader_link.rate_hz={rate_hz}",
            f"impairments.leader_link.loss={loss}", f"impairments.leader_link.latency_s={latency_s}",
            f"controller.lead_latency_s={latency_s}", f"controller.lead_extrap_s={max(0.5, 6.0 / rate_hz):g}"]


def _lag(lag_s):
    return ["impairments.thrusters.enabled=true", f"impairments.thrusters.lag_u_s={lag_s}",
            f"impairments.thrusters.lag_r_s={lag_s}", f"controller.act_lag_u_s={lag_s}", f"controller.act_lag_r_s={lag_s}"]


def _hull(frac):
    up, dn = 1.0 + frac, 1.0 - frac  # alternating over the coefficients: the worst of both signs
    return ["impairments.model.enabled=true", f"impairments.model.m11={up}", f"impairments.model.m22={dn}",
            f"impairments.model.m33={up}", f"impairments.model.d11={dn}", f"impairments.model.d22={up}",
            f"impairments.model.d33={dn}"]


RTK_OWN = _own(0.02, 0.3, 0.005, 0.02, 0.02)
GNSS_OWN = _own(1.0, 2.0, 0.02, 0.1, 0.1, nav=True)
RTK_LINK, GNSS_LINK = _link(5.0, 0.05, 0.05), _link(2.0, 0.2, 0.2)

CELLS: tuple[Cell, ...] = (
    Cell("nominal", "no impairment", ()),
    Cell("own-rtk", "own state: sigma 0.02 m, 0.3 deg, 0.005 rad/s, 0.02 m/s, 20 ms late", tuple(RTK_OWN), 0.02),
    Cell("own-gnss", "own state: sigma 1 m, 2 deg, 0.02 rad/s, 0.1 m/s, 100 ms late; navigation filter on",
         tuple(GNSS_OWN), 1.0),
    Cell("link-rtk", "leader 5 Hz, 5 % loss, 50 ms", tuple(RTK_LINK)),
    Cell("link-gnss", "leader 2 Hz, 20 % loss, 200 ms", tuple(GNSS_LINK)),
    Cell("lag-0.5", "thruster lag 0.5 s, compensated", tuple(_lag(0.5))),
    Cell("lag-1.0", "thruster lag 1 s, compensated", tuple(_lag(1.0))),
    Cell("hull-20", "controller's hull coefficients off by +-20 %", tuple(_hull(0.2))),
    Cell("hull-30", "controller's hull coefficients off by +-30 %", tuple(_hull(0.3))),
    Cell("rtk", "combined: own-rtk + link-rtk + lag-0.5 + hull-20", tuple(RTK_OWN + RTK_LINK + _lag(0.5) + _hull(0.2)),
         0.02),
    Cell("gnss", "combined: own-gnss + link-gnss + lag-1.0 + hull-30",
         tuple(GNSS_OWN + GNSS_LINK + _lag(1.0) + _hull(0.3)), 1.0),
)
CELLS_BY_NAME = {c.name: c for c in CELLS}
LAWS = {
    "practical": ("practical law (cp_rate yaw)", ()),
    "printed-yaw": ("printed yaw law (28)-(30), same limits", ("controller.yaw_mode=printed",)),
}
# Issue 10's targets for the practical law: (success rate, RMS median, RMS worst)
TARGETS = {"rtk": (0.98, 0.1, 0.3), "gnss": (0.95, 0.2, 0.5)}
