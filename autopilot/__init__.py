"""What runs onboard: one vessel's autopilot process.

    control/          the formation control law, pure (no I/O, no clocks, no globals)
    process.py        the loop that wires the parts below together (usv-autopilot, cli.py)
    roles/            follower, leader, virtual-leader relay: what the vessel tracks and commands
    pacing.py         what starts each tick: the wall clock (loop.py) or the plant's states (lockstep)
    own_state.py      usv/<id>/state in;  leader_input.py + leader_tracker.py  the leader's telemetry in
    mavlink_link.py   MAVLink endpoints, signing, readers;  mavlink_vehicle.py  the MAVLink protocol
    zenoh_link.py     zenoh session and the vessel's keys;  records.py  the messages of one tick
    param_store.py    the parameter table, persisted;  config.py  the vessel TOML;  recorder.py  MCAP
"""

__version__ = "0.1.0"
