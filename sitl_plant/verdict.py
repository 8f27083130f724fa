"""What a run's outcome is called, from the physics: the scenario's ``[verdict]`` table.

Three verdicts and one flag, each decided by named, documented bounds (no hidden cut-off):

- **diverged** — a state became non-finite or left physically meaningless bounds
  (``diverge_*``: far beyond anything a hull can do, so crossing one means the numbers blew up,
  not that the boat is fast). The simulator stops the run there.
- **converged** — not diverged, every follower's distance error stayed below ``settle_dist_m``
  over the whole last ``window_s``, and it is steady there: the error's linear trend over the
  window moves less than ``drift_dist_m`` (either way: a run still settling is not steady yet).
  The printed law on the circle fails this: its s2 mean keeps growing and the error with it,
  by 3-4 cm per 20 s at 80 s. (The sliding surface itself is no use as the test: its units
  differ per yaw law, and on the practical circle s_r sits at ~1e-4 rad/s, where any relative
  change looks large.)
- **bounded** — neither: finite, but not settled or still drifting (e.g. the printed law on the
  circle, whose s2 mean keeps growing).
- **too short** — the run is shorter than ``window_s``: nothing can be judged.

- flag **implausible** — the run did not diverge but passed a plausibility bound
  (``plausible_*``: a speed or yaw rate a ~120 t hull cannot reach, a thrust or moment beyond
  the stated thruster class). Reported beside the verdict, whichever it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from sitl_plant.tables import exact_fields

DIVERGED, CONVERGED, BOUNDED, TOO_SHORT = "diverged", "converged", "bounded", "too short"


class VerdictError(ValueError):
    """A [verdict] table is malformed; the message names the field."""


@dataclass(frozen=True)
class VerdictBounds:
    diverge_speed_ms: float  # |u|, |v| beyond this: diverged
    diverge_yaw_rate_rads: float  # |r| beyond this: diverged
    diverge_range_m: float  # |x|, |y| beyond this: diverged
    plausible_speed_ms: float  # peak |u|, |v| beyond this: implausible
    plausible_yaw_rate_rads: float  # peak |r| beyond this: implausible
    plausible_tau_u_n: float  # peak |tau_u| beyond this thruster class: implausible
    plausible_tau_r_nm: float  # peak |tau_r| beyond this: implausible
    settle_dist_m: float  # converged: |l - l_d| below this over the whole window
    window_s: float  # the judging (and RMS) window at the end of the run
    drift_dist_m: float  # converged: |trend of l - l_d| over the window below this

    @classmethod
    def from_table(cls, table: dict, where: str = "verdict") -> "VerdictBounds":
        names = [f.name for f in fields(cls)]
        exact_fields(table, names, where, VerdictError)
        for n in names:
            v = table[n]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v) or not v > 0:
                raise VerdictError(f"{where}.{n}: expected a number > 0, got {v!r}")
        return cls(**{n: float(table[n]) for n in names})


def divergence(x: np.ndarray, b: VerdictBounds) -> str | None:
    """Why the hull states x (N, 6) = (x, y, psi, u, v, r) count as diverged, or None."""
    a = np.abs(x)
    # one pass for the common case; NaN fails every comparison, so it lands in the slow path
    if a[:, 3:5].max() <= b.diverge_speed_ms and a[:, 5].max() <= b.diverge_yaw_rate_rads \
            and a[:, :2].max() <= b.diverge_range_m:
        return None
    if not np.all(np.isfinite(x)):
        return "non-finite state"
    if np.any(a[:, 3:5] > b.diverge_speed_ms):
        return f"speed beyond {b.diverge_speed_ms:g} m/s"
    if np.any(a[:, 5] > b.diverge_yaw_rate_rads):
        return f"yaw rate beyond {b.diverge_yaw_rate_rads:g} rad/s"
    return f"position beyond {b.diverge_range_m:g} m"


def implausible(peaks: dict, b: VerdictBounds) -> list[str]:
    """Plausibility bounds a follower's peaks (peak_u, peak_v, peak_r, peak_tau_u, peak_tau_r) pass."""
    out = []
    for key, bound, what in (("peak_u", b.plausible_speed_ms, "|u| {:.3g} m/s"),
                             ("peak_v", b.plausible_speed_ms, "|v| {:.3g} m/s"),
                             ("peak_r", b.plausible_yaw_rate_rads, "|r| {:.3g} rad/s"),
                             ("peak_tau_u", b.plausible_tau_u_n, "|tau_u| {:.3g} N"),
                             ("peak_tau_r", b.plausible_tau_r_nm, "|tau_r| {:.3g} N.m")):
        v = peaks.get(key)
        if v is not None and v > bound:
            out.append(what.format(v) + f" > {bound:g}")
    return out


def steadiness(t: np.ndarray, err_m: np.ndarray, b: VerdictBounds) -> dict:
    """Over the last window_s: settled below settle_dist_m?, the error's linear trend (m over the
    window), and steady = settled and |trend| <= drift_dist_m."""
    w = t >= t[-1] - b.window_s
    tw, ew = t[w], err_m[w]
    settled = bool(np.all(np.abs(ew) < b.settle_dist_m))
    ok = len(tw) > 2 and bool(np.all(np.isfinite(ew)))
    trend = float(np.polyfit(tw - tw[0], ew, 1)[0] * b.window_s) if ok else math.nan
    peak = float(np.max(np.abs(ew))) if len(ew) else math.nan  # nan if any is: max propagates it
    return {"settled": settled, "trend_m": trend, "steady": bool(settled and abs(trend) <= b.drift_dist_m),
            "peak_err_m": peak, "span_s": float(t[-1] - t[0]) if len(t) else 0.0}


def unsteady_reason(st: dict, b: VerdictBounds) -> str:
    """Which bound a follower's steadiness() failed, with the numbers ("" if steady over a whole
    window): the run shorter than window_s, |l - l_d| not below settle_dist_m over the window,
    or its trend beyond drift_dist_m."""
    if st["span_s"] < b.window_s:
        return f"measured for {st['span_s']:.1f} s, shorter than window_s = {b.window_s:g} s"
    if not st["settled"]:
        return (f"|l - l_d| reached {st['peak_err_m']:.3f} m in the last {b.window_s:g} s "
                f"(settle_dist_m = {b.settle_dist_m:g} m)")
    if not st["steady"]:
        return f"|l - l_d| drifting {st['trend_m']:+.3f} m per {b.window_s:g} s (drift_dist_m = {b.drift_dist_m:g} m)"
    return ""


def verdict(diverged: bool, duration_s: float, per_vessel: list[dict], b: VerdictBounds) -> str:
    """One word for the run from the steadiness() of each follower."""
    if diverged:
        return DIVERGED
    if duration_s < b.window_s:
        return TOO_SHORT
    return CONVERGED if per_vessel and all(v["steady"] for v in per_vessel) else BOUNDED
