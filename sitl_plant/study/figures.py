"""Paper-style figures (cf. Figs. 2-9): trajectories, distance/angle errors, velocities, and
forces/torques. Needs the ``sim`` extra (matplotlib); headless (Agg).

Every figure is written three times, same stem: a PNG for a quick look (``PNG_DPI``, 110 dpi;
``USV_FIGURE_DPI=300`` for print), and vector SVG and PDF for papers (``save``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_figures(res, scn, out_dir: Path, title: str = "") -> list[Path]:
    """Write the four PNGs of one run; returns their paths."""
    from autopilot.control.geometry import wrap_pi

    plt = _plt()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    t = res.t_s
    ids = res.follower_ids
    paths = []
    head = f"{scn.name} — {title}" if title else scn.name

    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.plot(res.leader[:, 1], res.leader[:, 0], "k--", lw=1.2, label=f"leader {scn.leader_id}")
    for i, vid in enumerate(ids):
        ax.plot(res.state[:, i, 1], res.state[:, i, 0], lw=1.2, label=f"usv{vid}")
        ax.plot(res.state[0, i, 1], res.state[0, i, 0], "o", ms=4, color=ax.lines[-1].get_color())
    ax.set_xlabel("East (m)")
    ax.set_ylabel("North (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{head}\ntrajectories (NED)", fontsize=9)
    paths.append(save(fig, out_dir / "trajectories.png", plt))

    err_l, err_a = [], []
    for i in range(len(ids)):
        g = scn.followers[i].geometry
        err_l.append(res.status["dist_m"][:, i] - g.dist_m)
        err_a.append(np.array([wrap_pi(a - g.angle_rad) for a in res.status["angle_rad"][:, i]]))
    paths.append(_two_panel(plt, t, ids, (err_l, "l − l_d (m)"), (err_a, "φ − φ_d (rad)"),
                            f"{head}\ndistance and angle errors of the control point", out_dir / "errors.png"))

    fig, axs = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    for i, vid in enumerate(ids):
        for j, (col, lab) in enumerate(((3, "u (m/s)"), (4, "v (m/s)"), (5, "r (rad/s)"))):
            axs[j].plot(t, res.state[:, i, col], lw=1, label=f"usv{vid}")
            axs[j].set_ylabel(lab)
    axs[0].plot(t, res.leader[:, 3], "k--", lw=1, label="leader")
    axs[-1].set_xlabel("time (s)")
    for a in axs:
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    axs[0].set_title(f"{head}\nvelocities", fontsize=9)
    paths.append(save(fig, out_dir / "velocities.png", plt))

    paths.append(_two_panel(plt, t, ids, ([res.tau[:, i, 0] for i in range(len(ids))], "τu (N)"),
                            ([res.tau[:, i, 1] for i in range(len(ids))], "τr (N·m)"),
                            f"{head}\nsurge thrust and yaw moment", out_dir / "forces.png"))
    return paths


def _two_panel(plt, t, ids, top, bottom, title: str, path: Path) -> Path:
    """Two stacked time plots, one line per follower: top = (series, ylabel), bottom likewise."""
    fig, axs = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for ax, (series, ylabel) in zip(axs, (top, bottom)):
        for y, vid in zip(series, ids):
            ax.plot(t, y, lw=0.9, label=f"usv{vid}")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axs[1].set_xlabel("time (s)")
    axs[0].set_title(title, fontsize=9)
    return save(fig, path, plt)


PNG_DPI = 110.0
VECTOR_FORMATS = ("svg", "pdf")


def png_dpi() -> float:
    """PNG resolution: USV_FIGURE_DPI (e.g. 300) when set, else PNG_DPI."""
    raw = os.environ.get("USV_FIGURE_DPI", "")
    try:
        dpi = float(raw) if raw else PNG_DPI
    except ValueError:
        raise ValueError(f"USV_FIGURE_DPI={raw!r} is not a number") from None
    if not 20.0 <= dpi <= 1200.0:
        raise ValueError(f"USV_FIGURE_DPI={raw!r} is outside 20 ... 1200")
    return dpi


def save(fig, path: Path, plt) -> Path:
    """path (.png) at png_dpi(), and the same figure as .svg and .pdf beside it; closes fig."""
    fig.tight_layout()
    fig.savefig(path, dpi=png_dpi())
    for ext in VECTOR_FORMATS:
        fig.savefig(path.with_suffix("." + ext))
    plt.close(fig)
    return path

