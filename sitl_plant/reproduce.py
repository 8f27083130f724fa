"""``usv-sim reproduce``: the paper's two scenarios x three controllers, the practical preset,
sensitivity sweeps over every choice the paper leaves open, control-rate sweeps, and a seeded
batch of random initial poses -> ``DIR/REPORT.md`` (+ figures and per-run metrics).

Every run is a ``runner.Job`` (scenario + preset + --set overrides), so any number in the report
can be regenerated alone with ``usv-sim run SCENARIO --preset P --set ...``; the overrides are
printed next to each result. Independent runs go to a process pool (all cores by default).
"""

from __future__ import annotations

import json
import math
import os
import random
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .runner import Job, clean_json, run_job
from .scenario import resolve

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
RMS_OK_M = 0.5


def _plan(out: Path, quick: bool) -> list[Job]:
    jobs: list[Job] = []
    dur = ("duration_s=20",) if quick else ()
    rates = (50, 500) if quick else RATES_HZ

    for scn in SCENARIOS:
        for key, (_, sets) in CONTROLLERS.items():
            jobs.append(Job(scn, "paper", sets + dur, str(out / "runs" / scn / key), True,
                            {"section": "main", "scn": scn, "ctrl": key}))
        jobs.append(Job(scn, "practical", dur, str(out / "runs" / scn / "practical"), True,
                        {"section": "main", "scn": scn, "ctrl": "practical"}))

        for key, (_, sets) in list(CONTROLLERS.items()) + [("practical", ("", ()))]:
            preset = "practical" if key == "practical" else "paper"
            for hz in rates:
                for eps in PERTURB_M[: 2 if quick else None]:
                    jobs.append(Job(scn, preset, sets + FINE_STEP + (f"control.rate_hz={hz}",) + _nudge(scn, eps) + dur,
                                    None, False, {"section": "rate", "scn": scn, "ctrl": key, "value": hz, "eps": eps}))

        sweeps = {
            "cp_offset_m": ("controller.cp_offset_m", (2.0, 5.0, 10.0, 20.0)),
            "leader_speed_ms": ("leader.speed_ms", (1.0, 2.0, 3.0)),
            "uf_min_ms": ("controller.uf_min_ms", (0.1, 0.5, 2.0)),
            "deriv_tau_s": ("controller.deriv_tau_s", (0.0, 0.05, 0.3, 1.0)),
            "sw_fn": ("controller.sw_fn", ("sgn", "sat")),
            "kv_sign": ("controller.kv_sign", (1, -1)),
            "sw2_sign": ("controller.sw2_sign", (-1, 1)),
        }
        if quick:
            sweeps = {k: (f, v[:2]) for k, (f, v) in list(sweeps.items())[:3]}
        for name, (field, values) in sweeps.items():
            for val in values:
                jobs.append(Job(scn, "paper", (f"{field}={val}",) + dur, None, False,
                                {"section": "sweep", "scn": scn, "ctrl": "bio+smc", "param": name, "value": val}))
        for name, (field, values) in {
            "cp_offset_m": ("controller.cp_offset_m", (5.0, 10.0, 20.0)),
            "leader_speed_ms": ("leader.speed_ms", (1.0, 2.0, 3.0)),
            "deriv_tau_s": ("controller.deriv_tau_s", (0.0, 0.1, 0.5)),
            "yr_max": ("controller.yr_max", (0.1, 0.3, 0.6)),
        }.items():
            for val in values[: 2 if quick else None]:
                jobs.append(Job(scn, "practical", (f"{field}={val}",) + dur, None, False,
                                {"section": "psweep", "scn": scn, "ctrl": "practical", "param": name, "value": val}))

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
        for label, preset, sets in steps:
            jobs.append(Job(scn, preset, sets + dur, None, False,
                            {"section": "steps", "scn": scn, "ctrl": "practical", "value": label}))

        # The speed jump is a property of the virtual law: compare both laws under the same, stable,
        # dynamic layer (backstepping (31)-(32); the practical layer without limits).
        for dyn_label, preset, dyn_sets in (
            ("backstepping dynamics (31)-(32)", "paper", ("controller.dynamic=backstepping",)),
            ("practical dynamics, no limits", "practical", ("controller.tau_u_max_n=inf", "controller.tau_r_max_nm=inf",
                                                            "controller.u_ref_max_ms=inf", "controller.u_ref_min_ms=-inf")),
        ):
            for virt in ("bioinspired", "backstepping"):
                jobs.append(Job(scn, preset, dyn_sets + (f"controller.virtual={virt}",) + dur, None, False,
                                {"section": "jump", "scn": scn, "ctrl": virt, "value": dyn_label}))

        rng = random.Random(20261213 + SCENARIOS.index(scn))
        for b in range(4 if quick else BATCH_SIZE):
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


def _progress(done: int, total: int, t0: float) -> None:
    el = time.time() - t0
    eta = el / max(done, 1) * (total - done)
    if sys.stderr.isatty():
        bar = "#" * int(30 * done / total)
        sys.stderr.write(f"\rreproduce [{bar:<30}] {done}/{total}  {el:5.0f}s elapsed, ~{eta:4.0f}s left")
        sys.stderr.flush()
    elif done == total or done % max(total // 10, 1) == 0:
        sys.stderr.write(f"reproduce: {done}/{total} runs, {el:.0f}s elapsed\n")


def reproduce(out_dir: str, jobs: int | None = None, quick: bool = False) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plan = _plan(out, quick)
    workers = jobs or os.cpu_count() or 1
    t0 = time.time()
    results = []
    sys.stderr.write(f"reproduce: {len(plan)} runs on {workers} worker(s) -> {out}\n")
    with ProcessPoolExecutor(max_workers=workers) as pool:
        futs = {pool.submit(run_job, j): j for j in plan}
        for i, fut in enumerate(as_completed(futs), 1):
            results.append(fut.result())
            _progress(i, len(plan), t0)
    if sys.stderr.isatty():
        sys.stderr.write("\n")
    (out / "all_metrics.json").write_text(json.dumps(clean_json(results), indent=1) + "\n")
    from .report import write_report

    path = write_report(out, results, quick=quick, elapsed_s=time.time() - t0, workers=workers)
    print(f"wrote {path}")
    return 0
