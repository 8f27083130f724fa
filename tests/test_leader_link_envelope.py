"""The robustness envelope's leader link at gnss grade (2 Hz, 20 % Gilbert-Elliott loss in bursts
of 2 on average, 200 ms; the `link-gnss` cell): poses that failed when the leader estimate froze
at LEAD_EXTRAP_S (3 s = 6 periods) during longer bursts now settle. Before LEAD_FADE_S these
runs ended 0.3-0.53 m RMS from the slot (line poses 28 and 47: bursts of 5 s and more in
the last 20 s); now ~0.002 m. Batched: seconds."""

from sitl_plant.metrics import controller_label, run_metrics
from sitl_plant.scenario import resolve
from sitl_plant.study.batch_sim import simulate_batch
from sitl_plant.study.robustness import plan
from sitl_plant.study.robustness_report import success

FAILED_BEFORE = {"paper-line": (28, 47), "paper-circle": (28, 47)}


def test_link_gnss_poses_that_froze_at_the_horizon_now_settle():
    jobs = [j for j in plan(["link-gnss"], 50, False) if j.tag["ctrl"] == "practical"
            and j.tag["value"] in FAILED_BEFORE[j.tag["scn"]]]
    assert len(jobs) == 4
    for scn_name in FAILED_BEFORE:
        group = [j for j in jobs if j.tag["scn"] == scn_name]
        scns = [resolve(j.scenario, j.preset, list(j.sets)) for j in group]
        assert all(s.controller.lead_extrap_s == 3.0 for s in scns)
        for j, scn, res in zip(group, scns, simulate_batch(scns)):
            m = run_metrics(res, scn, controller_label(scn.controller))
            worst = max(v["rms_distance_m"] for v in m["vessels"].values())
            assert success(m) and worst < 0.05, (scn_name, j.tag["value"], worst)
