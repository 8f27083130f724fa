"""CPU cost of the viewer channels (autopilot/viz.py ViewerFeed) per tick of a 50 Hz loop:
building and serializing them (kept message objects, 10 Hz of sim time), with the MCAP writes,
and what allocating the messages afresh per sample would cost instead. Thread CPU time, so a
loaded machine changes the numbers little.

    .venv/bin/python tests/benchmarks/bench_viz.py
"""

import os
import tempfile
import time

from autopilot.msgs import VesselState
from autopilot.recorder import McapRecorder
from autopilot.viz import VesselViz, ViewerFeed

N = 50_000
STATE = VesselState(schema_version=1, vessel_id=2, x_n_m=10, y_e_m=3, psi_rad=1.2, u_ms=2, v_ms=0.1, lat_deg=59.4,
                    lon_deg=10.4)


def per_tick_us(feed: ViewerFeed) -> float:
    t0 = time.thread_time_ns()
    for k in range(N):
        feed.start_tick()
        feed.record(k * 20_000_000, time.time_ns(), STATE, (5.0, 6.0))
    return (time.thread_time_ns() - t0) / N / 1e3


def main() -> None:
    print(f"build + serialize: {per_tick_us(ViewerFeed(2, 10.0, lambda *a: None, lambda *a: None)):.2f} us per tick")
    rec = McapRecorder(os.path.join(tempfile.mkdtemp(), "bench.mcap"))
    print(f"with the MCAP writes: {per_tick_us(ViewerFeed(2, 10.0, rec.write)):.2f} us per tick")
    t0 = time.thread_time_ns()
    for k in range(N):
        rec.write("usv/2/state_in", STATE, k, time.time_ns())
    print(f"for scale, one usv.v1 channel's MCAP write: {(time.thread_time_ns() - t0) / N / 1e3:.2f} us")
    rec.close()
    t0 = time.thread_time_ns()
    for k in range(N // 10):
        viz = VesselViz(2, 10.0)
        fix, tf = viz.pose(k, 59.4, 10.4, 10.0, 3.0, 1.2, 2.0, 0.1)
        fix.SerializeToString(), tf.SerializeToString(), viz.setpoint(k, (5.0, 6.0)).SerializeToString()
    print(f"allocated afresh: {(time.thread_time_ns() - t0) / (N // 10) / 1e3:.1f} us per 10 Hz sample "
          "(kept objects: 5 x the build + serialize figure)")


if __name__ == "__main__":
    main()
