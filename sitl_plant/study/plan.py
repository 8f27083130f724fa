"""The reproduction's experiment plan: which runs ``usv-sim reproduce`` makes, as ``Job``s.

The paper's two scenarios x three controllers, the practical preset, sensitivity sweeps over every
choice the paper leaves open, control-rate sweeps, and a seeded batch of random initial poses.
Shared by ``reproduce`` (which runs the plan) and ``report`` (which labels its sections).
"""

from __future__ import annotations

import math
import random
from pathlib import Path

from sitl_plant.scenario import resolve

from .runner import Job

SCENARIOS = ("paper-line", "paper-circle")
CONTROLLERS = {
    "bio+smc": ("bioinspired (17) + SMC (18)-(30)", ()),
    "bs+smc": ("backstepping (12) + SMC (18)-(30)", ("controller.virtual=backstepping",)),
    "bs+bs": ("backstepping (12) + backstepping dynamics (31)-(32)",
              ("controller.virtual=backstepping", "controller.dynamic=backstepping")),
}
RATES_HZ = (20, 50, 100, 200, 500, 1000)
FINE_STEP = ("physics.step_s=0.001",)  # divides every control period of the rate sweep
# A rate counts as stable only if the run is stable from the nominal start and from starts moved
# by these distances (m, every follower's x): the sgn-switched printed law is chaotic, and a
# single run can be stable by luck (a 1e-7 m nudge flips it at 500 Hz).
PERTURB_M = (0.0, 1e-6, 1e-3)
BATCH_SIZE = 50
# --quick: runs long enough for the 20 s judging window after the transient ([verdict] window_s)
QUICK_DURATION_S = 40.0


def make_plan(out: Path, quick: bool) -> list[Job]:
    """Every run of the reproduction, scenario by scenario, section by section."""
    dur = (f"duration_s={QUICK_DURATION_S:g}",) if quick else ()
    jobs: list[Job] = []
    for scn in SCENARIOS:
        for section in (_main_jobs, _rate_jobs, _sweep_jobs, _practical_sweep_jobs, _step_jobs, _jump_jobs, _batch_jobs):
            jobs += section(scn, out, quick, dur)
    return jobs


def _main_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """The paper's controllers and the practical preset, with figures."""
    jobs = [Job(scn, "paper", sets + dur, str(out / "runs" / scn / key), True, {"section": "main", "scn": scn, "ctrl": key})
            for key, (_, sets) in CONTROLLERS.items()]
    jobs.append(Job(scn, "practical", dur, str(out / "runs" / scn / "practical"), True,
                    {"section": "main", "scn": scn, "ctrl": "practical"}))
    return jobs


def _rate_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """Every controller at every control rate, from the nominal start and nudged starts."""
    jobs = []
    for key, (_, sets) in list(CONTROLLERS.items()) + [("practical", ("", ()))]:
        preset = "practical" if key == "practical" else "paper"
        for hz in (50, 500) if quick else RATES_HZ:
            for eps in PERTURB_M[: 1 if quick else None]:
                jobs.append(Job(scn, preset, sets + FINE_STEP + (f"control.rate_hz={hz}",) + _nudge(scn, eps) + dur,
                                None, False, {"section": "rate", "scn": scn, "ctrl": key, "value": hz, "eps": eps}))
    return jobs


def _sweep_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """The printed law, one open choice or disputed sign at a time."""
    sweeps = {
        "cp_offset_m": ("controller.cp_offset_m", (2.0, 4.0, 5.0, 8.0, 10.0, 20.0)),
        "leader_speed_ms": ("leader.speed_ms", (1.0, 2.0, 3.0)),
        "uf_min_ms": ("controller.uf_min_ms", (0.1, 0.5, 2.0)),
        "deriv_tau_s": ("controller.deriv_tau_s", (0.0, 0.05, 0.2, 0.3, 1.0)),
        "sw_fn": ("controller.sw_fn", ("sgn", "sat")),
        "kv_sign": ("controller.kv_sign", (1, -1)),
        "sw2_sign": ("controller.sw2_sign", (-1, 1)),
    }
    if quick:
        sweeps = {k: (f, v[:2]) for k, (f, v) in list(sweeps.items())[:3]}
    return [Job(scn, "paper", (f"{field}={val}",) + dur, None, False,
                {"section": "sweep", "scn": scn, "ctrl": "bio+smc", "param": name, "value": val})
            for name, (field, values) in sweeps.items() for val in values]


def _practical_sweep_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    sweeps = {
        "cp_offset_m": ("controller.cp_offset_m", (2.0, 4.0, 6.0, 8.0, 10.0)),
        "ff_mode": ("controller.ff_mode", ("printed", "geometry")),
        "leader_speed_ms": ("leader.speed_ms", (1.0, 2.0, 2.5)),
        "deriv_tau_s": ("controller.deriv_tau_s", (0.0, 0.1, 0.5)),
        "yr_max": ("controller.yr_max", (0.3, 0.5, 0.8)),
    }
    if quick:  # the two that matter most: the gain rule across d, and the feed-forward's bias
        sweeps = {k: (f, v[:2]) for k, (f, v) in sweeps.items() if k in ("cp_offset_m", "ff_mode")}
    return [Job(scn, "practical", (f"{field}={val}",) + dur, None, False,
                {"section": "psweep", "scn": scn, "ctrl": "practical", "param": name, "value": val})
            for name, (field, values) in sweeps.items() for val in values]


def _step_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """From the printed law to the practical preset, one change at a time."""
    limits = ("controller.tau_u_max_n=2e5", "controller.tau_r_max_nm=1e7")
    steps = [
        ("printed law, limits, 50 Hz", "paper", limits + ("control.rate_hz=50", "physics.step_s=0.01")),
        ("printed law, limits, 500 Hz", "paper", limits),
        ("+ boundary layers, no W feed-forward, 50 Hz", "paper",
         limits + ("control.rate_hz=50", "physics.step_s=0.01", "controller.sw_fn=sat", "controller.dist_ff=0")),
        ("practical without limits, 50 Hz", "practical", ("controller.tau_u_max_n=inf", "controller.tau_r_max_nm=inf")),
        ("practical with SMC sway law (28)-(30) instead of cp_rate, 50 Hz", "practical", ("controller.yaw_mode=printed",)),
        ("practical (cp_rate + limits), 50 Hz", "practical", ()),
    ]
    return [Job(scn, preset, sets + dur, None, False, {"section": "steps", "scn": scn, "ctrl": "practical", "value": label})
            for label, preset, sets in steps]


def _jump_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """The speed jump is a property of the virtual law: compare both laws under the same, stable,
    dynamic layer (backstepping (31)-(32); the practical layer without limits)."""
    layers = (
        ("backstepping dynamics (31)-(32)", "paper", ("controller.dynamic=backstepping",)),
        ("practical dynamics, no limits", "practical", ("controller.tau_u_max_n=inf", "controller.tau_r_max_nm=inf",
                                                        "controller.u_ref_max_ms=inf", "controller.u_ref_min_ms=-inf")),
    )
    return [Job(scn, preset, dyn_sets + (f"controller.virtual={virt}",) + dur, None, False,
                {"section": "jump", "scn": scn, "ctrl": virt, "value": dyn_label})
            for dyn_label, preset, dyn_sets in layers for virt in ("bioinspired", "backstepping")]


def _batch_jobs(scn: str, out: Path, quick: bool, dur: tuple) -> list[Job]:
    """Seeded random initial poses, the practical yaw law and the printed one side by side."""
    jobs = []
    rng = random.Random(20261213 + SCENARIOS.index(scn))
    for b in range(2 if quick else BATCH_SIZE):
        pose = _random_pose(scn, rng)
        jobs.append(Job(scn, "practical", pose + dur, None, False,
                        {"section": "batch", "scn": scn, "ctrl": "practical", "value": b}))
        # side by side: the printed yaw law (28)-(30) with the same limits, boundary layer and rate
        jobs.append(Job(scn, "practical", pose + ("controller.yaw_mode=printed",) + dur, None, False,
                        {"section": "batch", "scn": scn, "ctrl": "printed-yaw", "value": b}))
    return jobs


def _nudge(scn_name: str, eps_m: float) -> tuple[str, ...]:
    if eps_m == 0.0:
        return ()
    scn = resolve(scn_name, "paper")
    return tuple(f"followers.{f.vessel_id}.x_m={f.initial.x_m + eps_m!r}" for f in scn.followers)


def _random_pose(scn_name: str, rng: random.Random) -> tuple[str, ...]:
    """Each follower starts at rest 3-20 m from its slot, heading within +-90 deg of the leader."""
    from autopilot.control.geometry import slot_position, VesselState

    scn = resolve(scn_name, "practical")
    lead = VesselState(*scn.leader_path.state(0.0))
    sets = []
    for f in scn.followers:
        sx, sy = slot_position(lead, f.geometry)
        rad, brg = rng.uniform(3.0, 20.0), rng.uniform(-math.pi, math.pi)
        psi = lead.psi_rad + rng.uniform(-math.pi / 2, math.pi / 2)
        sets += [f"followers.{f.vessel_id}.x_m={sx + rad * math.cos(brg):.3f}",
                 f"followers.{f.vessel_id}.y_m={sy + rad * math.sin(brg):.3f}",
                 f"followers.{f.vessel_id}.psi_rad={psi:.4f}"]
    return tuple(sets)
