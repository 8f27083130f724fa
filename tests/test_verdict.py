"""Verdicts from the physics: the [verdict] bounds of sitl_plant/verdict.py, on synthetic series
whose answer is known, and on the scenario tables."""

import math

import numpy as np
import pytest

from sitl_plant.scenario import ScenarioError, resolve
from sitl_plant.verdict import BOUNDED, CONVERGED, DIVERGED, TOO_SHORT, VerdictBounds, divergence, implausible, \
    steadiness, unsteady_reason, verdict

B = resolve("paper-line").verdict
T = np.arange(0.0, 80.0, 0.02)


def test_scenario_bounds_are_the_documented_ones():
    assert B.diverge_yaw_rate_rads == 1e4 and B.diverge_speed_ms == 1000.0
    assert B.plausible_yaw_rate_rads == 1.0 and B.window_s == 20.0 and B.settle_dist_m == 0.5


def test_a_missing_or_bad_bound_is_a_scenario_error_naming_it():
    with pytest.raises(ScenarioError, match="verdict.window_s"):
        resolve("paper-line", None, ["verdict.window_s=-1"])
    with pytest.raises(ValueError, match="missing field"):
        VerdictBounds.from_table({"window_s": 20.0})
    with pytest.raises(ValueError, match="unknown field"):
        VerdictBounds.from_table(dict(vars(B), extra=1.0))


def test_divergence_only_beyond_the_meaningless_bounds():
    x = np.zeros((2, 6))
    x[0, 5] = 5.0  # 5 rad/s: the old hard-coded cut-off; implausible, not diverged
    assert divergence(x, B) is None
    x[0, 5] = 2e4
    assert "yaw rate" in divergence(x, B)
    x[0, 5] = math.nan
    assert divergence(x, B) == "non-finite state"
    x[0, 5], x[1, 3] = 0.0, 1500.0
    assert "speed" in divergence(x, B)


def test_implausible_names_each_bound_passed_and_only_those():
    ok = {"peak_u": 2.9, "peak_v": 0.5, "peak_r": 0.3, "peak_tau_u": 2e5, "peak_tau_r": 1e7}
    assert implausible(ok, B) == []  # at the thruster limit exactly: plausible
    bad = dict(ok, peak_r=5.0, peak_tau_r=1e12)
    got = implausible(bad, B)
    assert len(got) == 2 and "|r|" in got[0] and "tau_r" in got[1]


def test_settled_and_flat_is_converged():
    e = 3.0 * np.exp(-T / 2.0) + 0.001 * np.sin(T)
    st = steadiness(T, e, B)
    assert st["settled"] and st["steady"] and abs(st["trend_m"]) < B.drift_dist_m
    assert verdict(False, 80.0, [st], B) == CONVERGED
    assert unsteady_reason(st, B) == ""


def test_an_error_still_drifting_is_bounded_even_when_small():
    # 0.2 m and growing 2 cm per 20 s: settled under 0.5 m, but not a steady state
    e = 0.1 + 0.001 * T
    st = steadiness(T, e, B)
    assert st["settled"] and not st["steady"] and st["trend_m"] == pytest.approx(0.02, rel=1e-6)
    assert verdict(False, 80.0, [st], B) == BOUNDED
    assert unsteady_reason(st, B) == f"|l - l_d| drifting +0.020 m per {B.window_s:g} s (drift_dist_m = {B.drift_dist_m:g} m)"


def test_a_steady_offset_beyond_the_settle_bound_is_bounded():
    e = np.full_like(T, 0.6)
    e[-5] = -0.75  # the window's largest |error| is named, whatever its sign
    st = steadiness(T, e, B)
    assert not st["settled"] and verdict(False, 80.0, [st], B) == BOUNDED
    assert unsteady_reason(st, B).startswith(f"|l - l_d| reached 0.750 m in the last {B.window_s:g} s")


def test_a_run_shorter_than_the_window_says_so():
    t = np.arange(0.0, 0.5 * B.window_s, 0.02)
    st = steadiness(t, np.zeros_like(t), B)
    assert unsteady_reason(st, B) == f"measured for {t[-1]:.1f} s, shorter than window_s = {B.window_s:g} s"


def test_diverged_and_too_short():
    st = steadiness(T, np.zeros_like(T), B)
    assert verdict(True, 80.0, [st], B) == DIVERGED
    assert verdict(False, 10.0, [st], B) == TOO_SHORT


def test_printed_law_on_the_circle_is_bounded_not_converged():
    """Its s2 mean keeps growing and the distance error with it (issue 10)."""
    from sitl_plant.metrics import run_metrics
    from sitl_plant.study.simulator import simulate

    scn = resolve("paper-circle", "paper")
    m = run_metrics(simulate(scn), scn, "paper")
    assert m["stable"] and m["verdict"] == BOUNDED, m
    assert max(abs(v["trend_distance_m"]) for v in m["vessels"].values()) > scn.verdict.drift_dist_m
    # and it says so: the bound each follower failed, in its metrics and in REPORT.md's line
    from sitl_plant.study.report import _verdict

    why = m["unsteady"]
    assert why and all(f"(drift_dist_m = {scn.verdict.drift_dist_m:g} m)" in r or "settle_dist_m" in r
                       for r in why.values())
    assert _verdict(m).startswith(f"{BOUNDED} (") and all(f"{vid}: {r}" in _verdict(m) for vid, r in list(why.items())[:2])
