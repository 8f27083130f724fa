"""ROBUSTNESS.md and its heat maps, from the runs of ``robustness.py`` (pure formatting)."""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import numpy as np

from .figures import save
from .plan import SCENARIOS
from .robustness_cells import CELLS, LAWS, TARGETS


def success(m: dict) -> bool:
    """Not diverged; every follower settled below the run's bound for the whole last window."""
    if not m["stable"] or not m.get("vessels"):
        return False
    last = m["duration_s"] - 20.0
    return all(v["settle_distance_s"] is not None and v["settle_distance_s"] <= last for v in m["vessels"].values())


def summarize(runs: list[dict]) -> dict:
    ok = [success(r) for r in runs]
    rms = sorted(max(v["rms_distance_m"] for v in r["vessels"].values()) for r in runs if r["stable"] and r.get("vessels"))
    peak = lambda key: max((v[key] for r in runs if r["stable"] for v in r["vessels"].values()), default=None)  # noqa: E731
    sat = [v["sat_share"] for r in runs if r["stable"] for v in r["vessels"].values() if v.get("sat_share") is not None]
    return {"n": len(runs), "ok": sum(ok), "rate": sum(ok) / len(runs) if runs else None,
            "diverged": sum(not r["stable"] for r in runs),
            "rms_median": float(np.median(rms)) if rms else None, "rms_worst": rms[-1] if rms else None,
            "peak_tau_u": peak("peak_tau_u"), "peak_tau_r": peak("peak_tau_r"),
            "sat_share": float(np.mean(sat)) if sat else None}


def _g(x, fmt="{:.3g}"):
    return "—" if x is None else fmt.format(x)


def write_robustness(out: Path, results: list[dict], quick: bool, elapsed_s: float, workers: int) -> Path:
    table = {}
    for r in results:
        t = r["tag"]
        table.setdefault((t["cell"], t["scn"], t["ctrl"]), []).append(r)
    summ = {k: summarize(v) for k, v in table.items()}
    L = []
    w = L.append
    w("# Robustness envelope\n")
    w(f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by `usv-sim robustness --out {out}`"
      f"{' --quick' if quick else ''}: {len(results)} runs, {elapsed_s:.0f} s on {workers} worker(s).\n")
    w("Each run: the practical preset at 50 Hz on a paper scenario, from a seeded random pose (each follower at rest "
      "3–20 m from its slot, heading within ±90° of the leader's), with the cell's impairments (seeds per pose) and "
      "the onboard settings a team would use for them. **Success** = not diverged, and every follower's *true* "
      "distance error settles below max(0.5 m, 3σ) and stays there over the last 20 s. RMS = true distance error over "
      "the last 20 s, worst follower of each run; peaks over every run that did not diverge; saturation = share of "
      "ticks with τu or τr at its limit.\n")
    w("| cell | what | scenario | law | runs | success | RMS median (m) | RMS worst (m) | peak τu (N) | peak τr (N·m) | saturated |")
    w("|---|---|---|---|---|---|---|---|---|---|---|")
    for c in CELLS:
        for scn in SCENARIOS:
            for law, (label, _) in LAWS.items():
                s = summ.get((c.name, scn, law))
                if s:
                    w(f"| {c.name} | {c.description} | {scn} | {label} | {s['n']} | {s['ok']} ({100 * s['rate']:.0f} %)"
                      f"{' — ' + str(s['diverged']) + ' diverged' if s['diverged'] else ''} | {_g(s['rms_median'])} | "
                      f"{_g(s['rms_worst'])} | {_g(s['peak_tau_u'])} | {_g(s['peak_tau_r'])} | "
                      f"{_g(s['sat_share'] and 100 * s['sat_share'], '{:.1f} %')} |")
    w("")
    _targets(w, summ)
    _figures(out, summ)
    w("![success rate](robustness_success.png) ![RMS median](robustness_rms.png)\n")
    p = out / "ROBUSTNESS.md"
    p.write_text("\n".join(L) + "\n")
    return p


def _targets(w, summ: dict) -> None:
    w("**Targets** (practical law): `rtk` ≥ 98 % success, RMS median ≤ 0.1 m, worst ≤ 0.3 m; `gnss` ≥ 95 %, "
      "median ≤ 0.2 m, worst ≤ 0.5 m, no divergence.\n")
    for cell, (rate, med, worst) in TARGETS.items():
        for scn in SCENARIOS:
            s = summ.get((cell, scn, "practical"))
            if not s:
                continue
            miss = []
            if s["rate"] < rate:
                miss.append(f"success {100 * s['rate']:.0f} % < {100 * rate:.0f} %")
            if s["rms_median"] is None or s["rms_median"] > med:
                miss.append(f"RMS median {_g(s['rms_median'])} m > {med} m")
            if s["rms_worst"] is None or s["rms_worst"] > worst:
                miss.append(f"RMS worst {_g(s['rms_worst'])} m > {worst} m")
            if s["diverged"]:
                miss.append(f"{s['diverged']} diverged")
            w(f"- `{cell}`, {scn}: " + ("**met**" if not miss else "**missed**: " + "; ".join(miss)))
    w("")


def _figures(out: Path, summ: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = [(scn, law) for scn in SCENARIOS for law in LAWS]
    rows = [c.name for c in CELLS if any((c.name, s, l) in summ for s, l in cols)]
    for key, fname, title, cmap in (("rate", "robustness_success.png", "success rate", "RdYlGn"),
                                    ("rms_median", "robustness_rms.png", "RMS distance error, median (m)", "viridis_r")):
        grid = np.array([[np.nan if summ.get((r, s, l)) is None or summ[(r, s, l)][key] is None else summ[(r, s, l)][key]
                          for s, l in cols] for r in rows], dtype=float)
        fig, ax = plt.subplots(figsize=(7, 0.45 * len(rows) + 1.5))
        im = ax.imshow(grid if key == "rate" else np.log10(np.maximum(grid, 1e-4)), cmap=cmap, aspect="auto")
        ax.set_xticks(range(len(cols)), [f"{s}\n{l}" for s, l in cols], fontsize=7)
        ax.set_yticks(range(len(rows)), rows, fontsize=8)
        for i in range(len(rows)):
            for j in range(len(cols)):
                if np.isfinite(grid[i, j]):
                    ax.text(j, i, f"{grid[i, j]:.0%}" if key == "rate" else f"{grid[i, j]:.3g}", ha="center",
                            va="center", fontsize=7)
        ax.set_title(title + ("" if key == "rate" else " (colour: log10)"))
        fig.colorbar(im, ax=ax)
        save(fig, out / fname, plt)
