"""Run metrics (the metrics.json schema shared with ``usv-gcs report``).

Distance and angle are those of the follower's control point P seen from the leader, the angle
relative to the leader's heading. settle = first time after which |l - l_d| < 0.5 m (angle:
< 0.05 rad) holds to the end (None if never); RMS over the last 20 s; tv = total variation of the
command sequence; peaks are absolute values. A scenario run also gets its verdict (diverged,
converged, bounded, too short) and the implausible flag from the scenario's [verdict] bounds
(sitl_plant/verdict.py); the settle threshold and the RMS window are then that table's.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.control.batch_math import wrap_pi as wrap_pi_array

from sitl_plant.verdict import implausible, steadiness, unsteady_reason, verdict

SETTLE_DIST_M = 0.5
SETTLE_ANGLE_RAD = 0.05
RMS_WINDOW_S = 20.0


def settle_time(t: np.ndarray, err_abs: np.ndarray, tol: float) -> float | None:
    """First time after which err_abs < tol holds to the end; None if it never does."""
    if len(t) == 0 or not err_abs[-1] < tol:
        return None
    bad = np.nonzero(~(err_abs < tol))[0]
    return float(t[0]) if len(bad) == 0 else float(t[bad[-1] + 1])


def _f(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


def vessel_metrics(t, dist_m, angle_rad, dist_d_m, angle_d_rad, state, tau, settle_dist_m: float = SETTLE_DIST_M,
                   window_s: float = RMS_WINDOW_S) -> dict:
    e_l = np.abs(dist_m - dist_d_m)
    e_a = np.abs(wrap_pi_array(np.asarray(angle_rad, dtype=float) - angle_d_rad))  # wrap_pi's bits, vectorized
    window = t >= (t[-1] - window_s) if len(t) else np.zeros(0, bool)
    return {
        "peak_u": _f(np.max(np.abs(state[:, 3]))),
        "peak_v": _f(np.max(np.abs(state[:, 4]))),
        "peak_r": _f(np.max(np.abs(state[:, 5]))),
        "peak_tau_u": _f(np.max(np.abs(tau[:, 0]))),
        "peak_tau_r": _f(np.max(np.abs(tau[:, 1]))),
        "settle_distance_s": settle_time(t, e_l, settle_dist_m),
        "settle_angle_s": settle_time(t, e_a, SETTLE_ANGLE_RAD),
        "rms_distance_m": _f(np.sqrt(np.mean(e_l[window] ** 2))),
        "rms_angle_rad": _f(np.sqrt(np.mean(e_a[window] ** 2))),
        "tv_tau_u": _f(np.sum(np.abs(np.diff(tau[:, 0])))),
        "tv_tau_r": _f(np.sum(np.abs(np.diff(tau[:, 1])))),
    }


def run_metrics(res, scn, controller_label: str) -> dict:
    b = scn.verdict
    out = {
        "scenario": res.scenario,
        "controller": controller_label,
        "stable": bool(res.stable),  # = not diverged
        "control_rate_hz": scn.control_rate_hz,
        "duration_s": scn.duration_s,
        "vessels": {},
    }
    if not res.stable:
        out["failure"] = res.failure
        out["failure_time_s"] = res.failure_time_s
    if len(res.t_s) < 2:
        out["verdict"], out["implausible"] = verdict(not res.stable, scn.duration_s, [], b), []
        return out
    out["references"] = {}
    steady, flags = [], []
    dist_all, angle_all = true_geometry(res, scn)
    for i, fs in enumerate(scn.followers):
        v = vessel_metrics(
            res.t_s, dist_all[:, i], angle_all[:, i],
            fs.geometry.dist_m, fs.geometry.angle_rad, res.state[:, i, :], res.tau[:, i, :],
            b.settle_dist_m, b.window_s,
        )
        st = steadiness(res.t_s, dist_all[:, i] - fs.geometry.dist_m, b)
        sat = np.logical_or(res.status["sat_u"][:, i] > 0, res.status["sat_r"][:, i] > 0)
        v.update(trend_distance_m=_f(st["trend_m"]), steady=st["steady"], sat_share=_f(np.mean(sat)))
        steady.append(st)
        flags += [f"{fs.vessel_id}: {x}" for x in implausible(v, b)]
        out["vessels"][str(fs.vessel_id)] = v
        out["references"][str(fs.vessel_id)] = {
            # virtual-velocity peaks: the "speed jump" is a property of the reference
            "peak_gamma_u": _f(np.nanmax(np.abs(res.status["gamma_u_ms"][:, i]))),
            "peak_gamma_v": _f(np.nanmax(np.abs(res.status["gamma_v_ms"][:, i]))),
            # signed extreme of the hull's surge speed (the speed jump as the boat feels it)
            "extreme_u": _f(res.state[int(np.argmax(np.abs(res.state[:, i, 3]))), i, 3]),
            "extreme_gamma_u": _f(res.status["gamma_u_ms"][int(np.nanargmax(np.abs(res.status["gamma_u_ms"][:, i]))), i]),
            # chatter index: total variation / (2 x peak) = number of full peak-to-peak swings
            "chatter_tau_u": _chatter(v["tv_tau_u"], v["peak_tau_u"]),
            "chatter_tau_r": _chatter(v["tv_tau_r"], v["peak_tau_r"]),
        }
    out["verdict"] = verdict(not res.stable, scn.duration_s, steady, b)
    out["implausible"] = flags
    # per follower that was not steady, the [verdict] bound it failed, with the numbers (the
    # vessels' own metrics stay numbers)
    out["unsteady"] = {str(fs.vessel_id): why for fs, st in zip(scn.followers, steady)
                       if res.stable and (why := unsteady_reason(st, b))}
    return out


def true_geometry(res, scn) -> tuple[np.ndarray, np.ndarray]:
    """(K, N) distance and angle of each follower's control point from the leader, from the true
    states. Without sensing impairments, the navigation filter or a leader-link model the
    controllers saw the truth and their own status fields are these numbers (used as they are);
    otherwise they are the controller's belief, and the metrics must not judge by it."""
    imp, p = scn.impairments, scn.controller
    if not (imp.own_state.enabled or imp.leader_link.enabled or p.nav_enable):
        return res.status["dist_m"], res.status["angle_rad"]
    d = p.cp_offset_m
    xs, lead = res.state, res.leader[:, None, :]
    lx = lead[..., 0] - (xs[..., 0] + d * np.cos(xs[..., 2]))  # (2), (4)
    ly = lead[..., 1] - (xs[..., 1] + d * np.sin(xs[..., 2]))
    ang = np.arctan2(-ly, -lx) - lead[..., 2]
    return np.hypot(lx, ly), np.remainder(ang + np.pi, 2 * np.pi) - np.pi


def _chatter(tv, peak):
    return None if not tv or not peak else tv / (2.0 * peak)


def controller_label(params) -> str:
    from autopilot.control import DynamicLaw, VirtualLaw, YawMode

    v = "bioinspired" if params.virtual == VirtualLaw.BIOINSPIRED else "backstepping"
    d = "smc" if params.dynamic == DynamicLaw.SMC else "backstepping"
    y = "" if params.yaw_mode == YawMode.PRINTED else "+cp_rate"
    return f"{v}+{d}{y}"
