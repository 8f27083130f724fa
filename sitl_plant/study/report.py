"""REPORT.md writer for ``usv-sim reproduce`` (pure formatting of the runs' metrics)."""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

from sitl_plant.scenario import resolve
from sitl_plant.verdict import BOUNDED, CONVERGED, DIVERGED

from .plan import CONTROLLERS, PERTURB_M, QUICK_DURATION_S, SCENARIOS


def _worst(m: dict, key: str, fn=max):
    vals = [v.get(key) for v in m.get("vessels", {}).values()]
    if not vals:
        return None
    if any(x is None for x in vals):
        return None
    return fn(vals)


def converged(m: dict) -> bool:
    """The run's verdict (sitl_plant/verdict.py) is 'converged'."""
    return m.get("verdict") == CONVERGED


def _n(x, fmt="{:.3g}") -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return fmt.format(x)
    return str(x)


def _first_two(reasons: list[str]) -> str:
    return "; ".join(reasons[:2]) + ("; …" if len(reasons) > 2 else "")


def _verdict(m: dict) -> str:
    """The verdict word, where it failed (or, bounded, which follower failed which bound:
    metrics.py ``unsteady``), and the implausible flag with its reasons."""
    v = m.get("verdict", "?")
    text = f"**{DIVERGED}** at {m.get('failure_time_s', 0):.2f} s ({m.get('failure')})" if v == DIVERGED else v
    why = [f"{vid}: {reason}" for vid, reason in sorted(m.get("unsteady", {}).items())]
    if v == BOUNDED and why:
        text += f" ({_first_two(why)})"
    flags = m.get("implausible") or []
    if flags:
        text += f" · *implausible* ({_first_two(flags)})"
    return text


def _row(m: dict) -> list[str]:
    v = m.get("vessels", {})
    refs = m.get("references", {})
    cells = []
    for vid in sorted(v):
        x = v[vid]
        ch = refs.get(vid, {}).get("chatter_tau_r")
        cells.append(
            f"{vid}: u {_n(x['peak_u'], '{:.2f}')}, settle {_n(x['settle_distance_s'], '{:.1f}')}/"
            f"{_n(x['settle_angle_s'], '{:.1f}')} s, rms {_n(x['rms_distance_m'], '{:.3f}')} m/"
            f"{_n(x['rms_angle_rad'], '{:.3f}')} rad, τu {_n(x['peak_tau_u'], '{:.2e}')}, τr {_n(x['peak_tau_r'], '{:.2e}')}, "
            f"chatter τr {_n(ch, '{:.0f}')}"
        )
    return cells


def _extreme_ref(m: dict, key: str):
    """The signed reference value of largest magnitude over the followers."""
    vals = [r.get(key) for r in m.get("references", {}).values() if r.get(key) is not None]
    return max(vals, key=abs) if vals else None


def _worst_ref(m: dict, key: str):
    vals = [r.get(key) for r in m.get("references", {}).values() if r.get(key) is not None]
    return max(vals) if vals else None


def _by(results, **kv):
    out = []
    for r in results:
        t = r.get("tag", {})
        if all(t.get(k) == v for k, v in kv.items()):
            out.append(r)
    return out


def _one(results, **kv):
    got = _by(results, **kv)
    return got[0] if got else None


def _sets(m: dict) -> str:
    return " ".join(f"--set {s}" for s in m.get("overrides", [])) or "(none)"


LABELS = {k: v[0] for k, v in CONTROLLERS.items()} | {"practical": "practical preset"}


def _paper_scenarios() -> dict:
    return {s: resolve(s, "paper") for s in SCENARIOS}


def write_report(out: Path, results: list[dict], quick: bool, elapsed_s: float, workers: int) -> Path:
    L: list[str] = []
    w = L.append
    w("# Reproduction report: bioinspired hybrid sliding-mode formation control\n")
    w(f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by `usv-sim reproduce --out {out}`"
      f"{' --quick' if quick else ''}: {len(results)} runs, {elapsed_s:.0f} s on {workers} worker(s).\n")
    if quick:
        w(f"> **Quick mode**: {QUICK_DURATION_S:g} s runs (long enough for the 20 s judging window after the "
          "transient) and few sweep points. Settling and RMS numbers are not comparable to the paper's 80 s runs; "
          "run without `--quick` for the real report.\n")
    w("Every run below is one `usv-sim run SCENARIO --preset P --set ...` (overrides shown), so each number can "
      "be regenerated alone. Metrics: distance/angle of the follower's control point seen from the leader; "
      "settle = first time after which |l − l_d| < 0.5 m (angle < 0.05 rad) holds to the end; RMS over the last 20 s; "
      "peaks are absolute. Verdicts (bounds in each scenario's `[verdict]` table, `sitl_plant/verdict.py`): "
      "*diverged* = a state non-finite or beyond physically meaningless bounds (|u|, |v| > 1000 m/s, |r| > 1e4 rad/s, "
      "|x|, |y| > 100 km; the run stops there); *converged* = every follower within 0.5 m of its slot over the whole "
      "last 20 s and steady there (the error's trend across the window < 1 cm); *bounded* = finite but not settled "
      "or still drifting; *implausible* = a flag beside any verdict when a peak passes what this hull can do "
      "(|u| > 10 m/s, |r| > 1 rad/s, |τu| > 2e5 N, |τr| > 1e7 N·m); "
      "*chatter* = total variation of the command / (2 × its peak), the number of full peak-to-peak swings "
      "(≈ 1–10 for a smooth transient, thousands when the sign flips every tick).\n")

    _choices(w, out, results)
    _main_table(w, out, results)
    _claims(w, out, results)
    _sensitivity(w, out, results)
    _rates(w, out, results)
    _practical(w, out, results)
    _batch(w, out, results)
    _robustness(w, out)
    p = out / "REPORT.md"
    p.write_text("\n".join(L) + "\n")
    return p


def _choices(w, out: Path, results: list[dict]) -> None:
    w("## 1. What the paper leaves open, and what we chose\n")
    w("| choice | paper-line | paper-circle | where |")
    w("|---|---|---|---|")
    scs = _paper_scenarios()

    def both(fn):
        return " | ".join(fn(scs[s]) for s in SCENARIOS)
    w(f"| leader path | {both(lambda s: type(s.leader_path).__name__ + (f' R={s.leader_path.radius_m:g} m' if hasattr(s.leader_path, 'radius_m') else ''))} | `leader.*` |")
    w(f"| leader speed | {both(lambda s: f'{s.leader_path.speed_ms:g} m/s')} | `leader.speed_ms` |")
    w(f"| control-point offset d | {both(lambda s: f'{s.controller.cp_offset_m:g} m')} | `controller.cp_offset_m` |")
    w(f"| k_v (27) | {both(lambda s: f'{s.controller.smc_kv:g} 1/s')} | `controller.smc_kv` |")
    w(f"| k6, k7 (31)-(32) | {both(lambda s: f'{s.controller.bs_k6:g}, {s.controller.bs_k7:g} 1/s')} | `controller.bs_k6/bs_k7` |")
    w(f"| Γ̇ estimate | {both(lambda s: f'dirty derivative τ={s.controller.deriv_tau_s:g} s')} | `controller.deriv_tau_s` |")
    w(f"| u_F floor in 1/u_F | {both(lambda s: f'{s.controller.uf_min_ms:g} m/s')} | `controller.uf_min_ms` |")
    w(f"| control rate (paper preset) | {both(lambda s: f'{s.control_rate_hz:g} Hz')} | `control.rate_hz` |")
    w(f"| physics step | {both(lambda s: f'{s.physics_step_s:g} s RK4')} | `physics.step_s` |")
    w("| initial velocities, filter states | u = v = r = 0; V = 0, ∫ = 0, derivative filters primed on the first tick | `followers.*` |")
    w("| disturbance known to the law | yes (W fed to (20), (28) as printed) for the paper preset; no for practical | `controller.dist_ff` |")
    w("| shunting discretisation | exact solution of (14) with the error held over the tick (stays in [−D, B]) | `controller.sh_disc` |")
    w("")


def _main_table(w, out: Path, results: list[dict]) -> None:
    w("## 2. The paper's scenarios × controllers\n")
    w("Paper preset = the law as printed, the paper's gains, disputed signs as printed, the disturbance fed forward, "
      "no actuator limits; practical = section 6.\n")
    w("| scenario | controller | rate | result | per follower: peak u, settle dist/angle, RMS dist/angle, peak τu, τr |")
    w("|---|---|---|---|---|")
    for scn in SCENARIOS:
        for key in list(CONTROLLERS) + ["practical"]:
            m = _one(results, section="main", scn=scn, ctrl=key)
            if m:
                w(f"| {scn} | {LABELS[key]} | {m['control_rate_hz']:g} Hz | {_verdict(m)} | {'<br>'.join(_row(m))} |")
    w("")
    for scn in SCENARIOS:
        w(f"### {scn}\n")
        for key in list(CONTROLLERS) + ["practical"]:
            d = Path("runs") / scn / key
            if (out / d / "trajectories.png").exists():
                w(f"**{LABELS[key]}**\n")
                w(f"![trajectories]({d}/trajectories.png) ![errors]({d}/errors.png)")
                w(f"![velocities]({d}/velocities.png) ![forces]({d}/forces.png)\n")


def _claims(w, out: Path, results: list[dict]) -> None:
    w("## 3. The paper's headline claims\n")
    bio_l = _one(results, section="main", scn="paper-line", ctrl="bio+smc")
    bs_l = _one(results, section="main", scn="paper-line", ctrl="bs+smc")
    bio_c = _one(results, section="main", scn="paper-circle", ctrl="bio+smc")
    if bio_l and bs_l:
        pb, pk = _worst(bio_l, "peak_u"), _worst(bs_l, "peak_u")
        note = ""
        if not bs_l["stable"]:
            note = (f" The backstepping + SMC run goes unstable ({bs_l.get('failure')} at "
                    f"{bs_l.get('failure_time_s') or 0.0:.2f} s), so its peak is the peak before failure; the "
                    "comparison that isolates the virtual law is the table below.")
        w(f"- **Speed jump**, with the printed SMC below each law (line): backstepping virtual law peak surge "
          f"{_n(pk, '{:.2f}')} m/s, bioinspired {_n(pb, '{:.2f}')} m/s.{note}")
    jumps = _by(results, section="jump")
    if jumps:
        w("")
        w("  Same dynamic layer under both virtual laws. Γu is the virtual surge reference, u the hull's surge "
          "speed; 'extreme' is the signed value of largest magnitude over both followers (negative = astern):\n")
        w("  | scenario | dynamic layer | virtual law | result | extreme Γu (m/s) | extreme u (m/s) | peak |Γv| (m/s) |")
        w("  |---|---|---|---|---|---|---|")
        for scn in SCENARIOS:
            for r in _by(results, section="jump", scn=scn):
                w(f"  | {scn} | {r['tag']['value']} | {r['tag']['ctrl']} | {_verdict(r)} | "
                  f"{_n(_extreme_ref(r, 'extreme_gamma_u'), '{:+.2f}')} | {_n(_extreme_ref(r, 'extreme_u'), '{:+.2f}')} | "
                  f"{_n(_worst_ref(r, 'peak_gamma_v'), '{:.2f}')} |")
        w("")
        for scn in SCENARIOS:
            for dyn in sorted({r["tag"]["value"] for r in jumps}):
                b = _one(results, section="jump", scn=scn, ctrl="bioinspired", value=dyn)
                k = _one(results, section="jump", scn=scn, ctrl="backstepping", value=dyn)
                if b and k:
                    gb, gk = _worst_ref(b, "peak_gamma_u"), _worst_ref(k, "peak_gamma_u")
                    ub, uk = _extreme_ref(b, "extreme_u"), _extreme_ref(k, "extreme_u")
                    if gb and gk and ub is not None and uk is not None:
                        w(f"  - {scn}, {dyn}: reference |Γu| peaks at {gk:.2f} m/s (backstepping) vs {gb:.2f} m/s "
                          f"(bioinspired); the hull's own surge speed peaks at {uk:+.2f} m/s vs {ub:+.2f} m/s "
                          f"({'the bioinspired hull is slower' if abs(ub) < abs(uk) else 'the bioinspired hull is NOT slower'}"
                          f"{', astern' if ub < 0 else ''}).")
        w("")
    if bio_l:
        st = _worst(bio_l, "settle_distance_s")
        w(f"- **Convergence, line** (\"a few seconds\"): distance settles by {_n(st, '{:.1f}')} s "
          f"({'reproduced' if st is not None and st <= 10 else 'not reproduced'}); angle by {_n(_worst(bio_l, 'settle_angle_s'), '{:.1f}')} s.")
    if bio_c:
        st = _worst(bio_c, "settle_distance_s")
        w(f"- **Convergence, circle** (\"about 20 s\"): distance settles by {_n(st, '{:.1f}')} s "
          f"({'consistent' if st is not None and st <= 30 else 'not reproduced'}); {_verdict(bio_c)}.")
    for m, scn in ((bio_l, "line"), (bio_c, "circle")):
        if m and m.get("vessels"):
            ratios = []
            for v in m["vessels"].values():
                if v["peak_tau_r"]:
                    ratios.append(v["tv_tau_r"] / (2 * v["peak_tau_r"]))
            rr = max(ratios) if ratios else None
            w(f"- **Smoothness, {scn}**: total variation of τr = {_n(rr, '{:.0f}')} × (2 × peak), i.e. the yaw moment "
              f"swings peak-to-peak about that many times ({'chattering: the no-chattering claim is not reproduced' if rr and rr > 20 else 'smooth: reproduced'}); "
              f"peak τu {_n(_worst(m, 'peak_tau_u'), '{:.2e}')} N, peak τr {_n(_worst(m, 'peak_tau_r'), '{:.2e}')} N·m "
              f"(paper figures: ~1e6–1e7 N and ~1e9 N·m).")
    w("")


def _sensitivity(w, out: Path, results: list[dict]) -> None:
    w("## 4. Sensitivity of the printed law (bioinspired + SMC, paper preset), one choice at a time\n")
    w("Includes the disputed signs: `kv_sign` (+1 printed (28), −1 from (27)) and `sw2_sign` (−1 printed (29), "
      "+1 from the model derivation). The v_L sign of (12)/(17) has no effect here: the virtual leader has v_L = 0.\n")
    params = []
    for r in _by(results, section="sweep"):
        if r["tag"]["param"] not in params:
            params.append(r["tag"]["param"])
    for p in params:
        w(f"**{p}**\n")
        w("| scenario | value | result | per follower | overrides |")
        w("|---|---|---|---|---|")
        for scn in SCENARIOS:
            for r in _by(results, section="sweep", scn=scn, param=p):
                w(f"| {scn} | {r['tag']['value']} | {_verdict(r)} | {'<br>'.join(_row(r))} | `{_sets(r)}` |")
        w("")
    w("Why the printed switching sign (29) is the one that works: Γv contains −d r_F (the control-point lever), so "
      "Γ̇v, and with it s2 = Γ̇ev + …, contains +d ṙ_F. The yaw torque therefore acts on s2 directly (relative degree "
      "one) with a positive sign, and the reaching term must enter with −sgn(s2): the printed sign. The model "
      "derivation that treats Γ̇v as exogenous only sees the slower path through −m11 u r / m22 and gets the opposite sign.\n")


def _rates(w, out: Path, results: list[dict]) -> None:
    scs = _paper_scenarios()
    w("## 5. Control rate 20–1000 Hz (sampled data, command held between ticks)\n")

    w("Physics step 1 ms in all rows. Each cell is the nominal start plus starts nudged by "
      f"{', '.join(f'{e:g}' for e in PERTURB_M[1:])} m: ✓ all converged, ~ none diverged but not all converged "
      "(bounded), ✗ k/n runs diverged (earliest failure time); ! one or more implausible.\n")
    keys = list(CONTROLLERS) + ["practical"]
    rates_seen = sorted({r["tag"]["value"] for r in _by(results, section="rate")})
    w("| scenario | controller | " + " | ".join(f"{hz} Hz" for hz in rates_seen) + " | minimum stable rate |")
    w("|---|---|" + "---|" * len(rates_seen) + "---|")
    min_rate: dict[tuple[str, str], float | None] = {}
    for scn in SCENARIOS:
        for key in keys:
            cells, stab = [], {}
            for hz in rates_seen:
                rs = _by(results, section="rate", scn=scn, ctrl=key, value=hz)
                if not rs:
                    cells.append("")
                    continue
                stab[hz] = all(r["stable"] for r in rs)
                bad = [r for r in rs if not r["stable"]]
                mark = "!" if any(r.get("implausible") for r in rs) else ""
                if not bad:
                    cells.append(("✓" if all(converged(r) for r in rs) else "~") + mark)
                else:
                    first = min(r.get("failure_time_s") or 0.0 for r in bad)
                    cells.append(f"✗ {len(bad)}/{len(rs)} ({first:.2f}s)")
            ok = None
            for hz in sorted(stab, reverse=True):
                if stab[hz]:
                    ok = hz
                else:
                    break
            min_rate[(scn, key)] = ok
            w(f"| {scn} | {LABELS[key]} | " + " | ".join(cells) + f" | {_n(ok, '{:g} Hz')} |")
    w("")
    w("\"Minimum stable rate\" = the lowest rate from which no higher rate in the sweep diverges.\n")
    for scn in SCENARIOS:
        mr = min_rate.get((scn, "bio+smc"))
        pr = scs[scn].control_rate_hz
        w(f"- {scn}: paper preset runs at {pr:g} Hz; measured minimum for the printed law: {_n(mr, '{:g} Hz')} "
          f"({'consistent' if mr is not None and abs(mr - pr) < 1e-9 else 'MISMATCH: update presets.paper.control.rate_hz in ' + scn + '.toml'}).")
    w("")


def _practical(w, out: Path, results: list[dict]) -> None:
    prac = resolve(SCENARIOS[0], "practical").controller
    w("## 6. The practical preset (what the autopilot runs by default)\n")
    w(f"Limits: |τu| ≤ {prac.tau_u_max_n:.3g} N and |τr| ≤ {prac.tau_r_max_nm:.3g} N·m. For this 120 t hull "
      f"2e5 N gives a top speed τu/d11 ≈ {prac.tau_u_max_n / prac.mdl_d11:.1f} m/s and 1.7 m/s² of acceleration; 1e7 N·m "
      f"gives {prac.tau_r_max_nm / prac.mdl_m33:.3f} rad/s² of yaw acceleration and a steady yaw rate up to "
      f"{prac.tau_r_max_nm / prac.mdl_d33:.2f} rad/s: the order of a real waterjet/propeller installation, "
      "two to three orders of magnitude below what the printed law asks for.\n")
    w("What changes from the printed law, and why:\n")
    w("1. **Bioinspired virtual velocity (17) kept for the feedback** (same shunting gains): it is the part that bounds the "
      f"reference. Its leader-velocity feed-forward is rotated by the raw heading error e_ψ instead of V_ψ "
      "(`ff_mode = geometry`): at the slot the feedback terms vanish and Γ must equal the slot's own velocity, which "
      "needs the actual heading error; on the circle the hull crabs (e_ψ ≈ 0.43 rad against V_ψ ≈ 0.30 rad) and the "
      "printed rotation left a steady 0.24 / 0.19 m offset. The gain is scaled to the control-point offset, "
      f"k = {prac.k_per_d:g}·d (`k_per_d`): the yaw-rate reference is ≈ k V_y / d, so k/d is the lateral loop's gain and "
      "keeping it fixed makes one tuning hold for d = 2–10 m (k = 3 with d = 4 m limit-cycles). "
      f"Γu is clamped to [{prac.u_ref_min_ms:g}, {prac.u_ref_max_ms:g}] m/s (`u_ref_min_ms`, `u_ref_max_ms`): no reversing "
      "(Assumption 1), peak |u| ≤ 3 m/s.")
    w(f"2. **Surge SMC (18)–(22) kept** (λ1 = {prac.smc_lam1:g} 1/s), with a boundary layer sat(s1/φ1), φ1 = 0.5 m/s, η1 = 2e4 N (above the "
      "disturbance bound 4e3 N, which the law no longer knows: `dist_ff = 0`); the integral of (18) is frozen while "
      "τu is saturated (conditional-integration anti-windup).")
    w("3. **Yaw channel replaced**: the sway SMC (28)–(30) asks for a yaw moment ~ m22 m33/(m11 u_F) ≈ 1e8/u_F N·m "
      "per unit of its bracket, so with a realistic limit it is saturated almost all the time and becomes a bang-bang "
      "law. In these scenarios it still converges (rows below), but its yaw moment flips between ±limit on most "
      "ticks (chatter column): no thruster can do that, and the paper's no-chattering claim is lost. Instead the "
      "lateral row at the control point is solved for the yaw rate: v_F + d r_F = Γv + d r_F ⇒ "
      f"r_ref = r_F + (Γv − v_F)/d, bounded to ±{prac.yr_max:g} rad/s (`yr_max`), and tracked by a yaw-rate sliding loop "
      "s_r = e_r + λ ∫e_r with boundary layer and anti-windup. Heading is then the stable internal dynamics of the "
      "control point (time constant ≈ d/u_L).")
    w("4. Derivatives by a 0.1 s dirty derivative; 50 Hz control; 10 ms physics step.\n")
    w("**Before / after** (both scenarios):\n")
    w("| scenario | variant | result | per follower |")
    w("|---|---|---|---|")
    for scn in SCENARIOS:
        for r in _by(results, section="steps", scn=scn):
            w(f"| {scn} | {r['tag']['value']} | {_verdict(r)} | {'<br>'.join(_row(r))} |")
    w("")
    for scn in SCENARIOS:
        pr = _one(results, section="steps", scn=scn, value="printed law, limits, 50 Hz")
        cp = _one(results, section="steps", scn=scn, value="practical (cp_rate + limits), 50 Hz")
        if pr and cp and pr["stable"] and cp["stable"]:
            ticks = pr["duration_s"] * pr["control_rate_hz"]
            w(f"- {scn}: printed yaw law with limits — yaw-moment sign flips on "
              f"~{100 * (_worst_ref(pr, 'chatter_tau_r') or 0) / ticks:.0f} % of the {ticks:.0f} ticks; "
              f"practical — {_n(_worst_ref(cp, 'chatter_tau_r'), '{:.0f}')} full swings in the whole run.")
    w("")
    w("**Practical-preset sensitivity**:\n")
    w("| scenario | parameter | value | result | per follower |")
    w("|---|---|---|---|---|")
    for scn in SCENARIOS:
        for r in _by(results, section="psweep", scn=scn):
            w(f"| {scn} | {r['tag']['param']} | {r['tag']['value']} | {_verdict(r)} | {'<br>'.join(_row(r))} |")
    w("")


def _batch(w, out: Path, results: list[dict]) -> None:
    w("**Seeded batch of random initial poses** (each follower at rest 3–20 m from its slot in a random direction, "
      "heading within ±90° of the leader's; seeds fixed in `sitl_plant/study/plan.py`):\n")
    w("| scenario | yaw law | runs | stable | converged | worst RMS distance (m) | worst settle (s) | peak |τu| (N) | peak |τr| (N·m) | median chatter τr |")
    w("|---|---|---|---|---|---|---|---|---|---|")
    failures = []
    for scn, yaw in [(s_, y_) for s_ in SCENARIOS for y_ in ("practical", "printed-yaw")]:
        b = _by(results, section="batch", scn=scn, ctrl=yaw)
        if not b:
            continue
        chat = sorted(x for x in (_worst_ref(r, "chatter_tau_r") for r in b if r["stable"]) if x is not None)
        med_chat = chat[len(chat) // 2] if chat else None
        conv = [r for r in b if converged(r)]
        rms = [_worst(r, "rms_distance_m") for r in b if r["stable"]]
        st = [_worst(r, "settle_distance_s") for r in conv]
        tu = [_worst(r, "peak_tau_u") for r in b if r["stable"]]
        tr = [_worst(r, "peak_tau_r") for r in b if r["stable"]]
        yaw_label = "cp_rate (practical)" if yaw == "practical" else "printed (28)-(30), same limits"
        w(f"| {scn} | {yaw_label} | {len(b)} | {sum(r['stable'] for r in b)} | {len(conv)} ({100 * len(conv) / len(b):.0f} %) | "
          f"{_n(max([x for x in rms if x is not None], default=None), '{:.3f}')} | {_n(max(st, default=None), '{:.1f}')} | "
          f"{_n(max([x for x in tu if x is not None], default=None), '{:.3g}')} | {_n(max([x for x in tr if x is not None], default=None), '{:.3g}')} | {_n(med_chat, '{:.0f}')} |")
        if yaw == "practical":
            failures += [(scn, r) for r in b if not converged(r)]
    w("")
    if failures:
        w("Runs that did not converge (regenerate with `usv-sim run SCENARIO --preset practical` and these overrides):\n")
        for scn, r in failures[:20]:
            w(f"- {scn} #{r['tag']['value']} (practical): {_verdict(r)}; `{_sets(r)}`")
        w("")


def _robustness(w, out: Path) -> None:
    """Section 7: the envelope, when ``usv-sim reproduce --robustness`` (or ``usv-sim robustness
    --out DIR/robustness``) wrote one beside this report."""
    src = out / "robustness" / "ROBUSTNESS.md"
    w("## 7. Robustness envelope (sensing, leader link, thrusters, hull model)\n")
    if not src.exists():
        w("Not run with this report: `usv-sim reproduce --robustness` (or `usv-sim robustness --out "
          f"{out}/robustness`) adds it here.\n")
        return
    for line in src.read_text().splitlines()[1:]:
        w(line.replace("](robustness_", "](robustness/robustness_"))
