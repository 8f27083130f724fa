"""usv-sim as a user runs it: a real process, files read back."""

import json
import subprocess

import numpy as np
import pytest

from conftest import cli

KEYS = {"peak_u", "peak_v", "peak_r", "peak_tau_u", "peak_tau_r", "settle_distance_s", "settle_angle_s",
        "rms_distance_m", "rms_angle_rad", "tv_tau_u", "tv_tau_r", "trend_distance_m", "steady", "sat_share"}


@pytest.mark.parametrize("name", ["paper-line", "paper-circle"])
def test_run_writes_metrics_series_and_figures(tmp_path, name):
    out = tmp_path / "d"
    p = subprocess.run([cli("usv-sim"), "run", name, "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["scenario"] == name and m["stable"] is True and m["preset"] == "paper"
    assert set(m["vessels"]) == {"2", "3"}
    for v in m["vessels"].values():
        assert set(v) == KEYS
        assert v["settle_distance_s"] is not None
    for png in ("trajectories", "errors", "velocities", "forces"):
        assert (out / f"{png}.png").stat().st_size > 10_000
        assert (out / f"{png}.svg").read_text().lstrip().startswith("<?xml") and "<svg" in (out / f"{png}.svg").read_text()
        assert (out / f"{png}.pdf").read_bytes()[:5] == b"%PDF-"
    z = np.load(out / "timeseries.npz")
    assert z["state"].shape[1:] == (2, 6) and np.all(np.isfinite(z["state"]))
    assert json.loads((out / "scenario.json").read_text())["name"] == name


def test_bad_override_exits_2_with_message(tmp_path):
    p = subprocess.run([cli("usv-sim"), "run", "paper-line", "--set", "controller.k1=-3", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "K1" in p.stderr and "out of range" in p.stderr
    assert not (tmp_path / "metrics.json").exists()


def test_unstable_run_exits_3(tmp_path):
    p = subprocess.run([cli("usv-sim"), "run", "paper-line", "--set", "control.rate_hz=50",
                        "--set", "physics.step_s=0.01", "--out", str(tmp_path), "--no-figures"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 3, p.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["stable"] is False and m["failure_time_s"] > 0


def test_a_run_that_does_not_settle_says_which_bound_and_by_how_much(tmp_path):
    """A settle bound tighter than the run's last-window error: verdict "bounded", and each
    follower's line (stderr) and metrics give the peak |l - l_d| over the window, which must be
    the one in the run's own time series."""
    p = subprocess.run([cli("usv-sim"), "run", "paper-line", "--set", "verdict.settle_dist_m=0.001",
                        "--out", str(tmp_path), "--no-figures"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["verdict"] == "bounded"
    z = np.load(tmp_path / "timeseries.npz")
    scn = json.loads((tmp_path / "scenario.json").read_text())
    window_s = scn["verdict"]["window_s"]
    window = z["t_s"] >= z["t_s"][-1] - window_s
    for i, f in enumerate(scn["followers"]):
        peak = float(np.max(np.abs(z["status_dist_m"][window, i] - f["dist_m"])))
        assert peak > 0.001
        reason = f"|l - l_d| reached {peak:.3f} m in the last {window_s:g} s (settle_dist_m = 0.001 m)"
        assert m["unsteady"][str(f["id"])] == reason
        assert f"follower {f['id']} not converged: {reason}" in p.stderr


def test_reproduce_quick_writes_report(tmp_path):
    p = subprocess.run([cli("usv-sim"), "reproduce", "--quick", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    report = (tmp_path / "REPORT.md").read_text()
    for heading in ("## 2.", "## 3.", "## 5. Control rate", "## 6. The practical preset", "Seeded batch"):
        assert heading in report
    assert (tmp_path / "runs" / "paper-line" / "practical" / "trajectories.png").exists()
    results = json.loads((tmp_path / "all_metrics.json").read_text())
    assert len(results) > 50
    prac = [r for r in results if r["tag"].get("section") == "main" and r["tag"]["ctrl"] == "practical"]
    assert len(prac) == 2 and all(r["verdict"] == "converged" for r in prac)
    assert all(v["rms_distance_m"] <= 0.01 for r in prac for v in r["vessels"].values())
    # --quick runs are long enough to judge: every verdict is one of the four, none "too short"
    assert {r["verdict"] for r in results} <= {"converged", "bounded", "diverged"}
    ff = {r["tag"]["value"]: r for r in results if r["tag"].get("section") == "psweep"
          and r["tag"]["param"] == "ff_mode" and r["tag"]["scn"] == "paper-circle"}
    assert max(v["rms_distance_m"] for v in ff["printed"]["vessels"].values()) > 0.1  # the bias, visible
    assert "implausible" in report and "bounded" in report


def test_robustness_quick_writes_the_envelope(tmp_path):
    p = subprocess.run([cli("usv-sim"), "robustness", "--quick", "--poses", "1", "--cells", "nominal,lag-1.0",
                        "--out", str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "robustness: 8/8 runs" in p.stderr  # the progress report
    report = (tmp_path / "ROBUSTNESS.md").read_text()
    assert "| lag-1.0 |" in report and "printed yaw law" in report
    assert (tmp_path / "robustness_success.png").exists() and (tmp_path / "robustness_rms.png").exists()
    runs = json.loads((tmp_path / "robustness.json").read_text())
    prac = [r for r in runs if r["tag"]["ctrl"] == "practical"]
    assert len(prac) == 4 and all(r["verdict"] == "converged" for r in prac)
    # a compensated 1 s thruster lag holds the slot as tightly as no lag
    assert all(v["rms_distance_m"] <= 0.01 for r in prac for v in r["vessels"].values())
    bad = subprocess.run([cli("usv-sim"), "robustness", "--quick", "--cells", "nope", "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "unknown cell" in bad.stderr


def test_figures_are_png_at_the_asked_dpi_and_vector_svg_and_pdf(tmp_path, monkeypatch):
    import struct

    from sitl_plant.study import figures

    plt = figures._plt()
    for dpi, expect_px in (("", 4 * figures.PNG_DPI), ("300", 1200)):
        monkeypatch.setenv("USV_FIGURE_DPI", dpi)
        fig, ax = plt.subplots(figsize=(4, 3))
        ax.plot([0, 1], [0, 1])
        path = figures.save(fig, tmp_path / f"f{dpi}.png", plt)
        width_px = struct.unpack(">I", path.read_bytes()[16:20])[0]  # PNG IHDR width
        assert width_px == round(expect_px), (dpi, width_px)
        assert path.with_suffix(".pdf").read_bytes()[:5] == b"%PDF-" and "<svg" in path.with_suffix(".svg").read_text()
    monkeypatch.setenv("USV_FIGURE_DPI", "lots")
    with pytest.raises(ValueError, match="USV_FIGURE_DPI"):
        figures.png_dpi()
