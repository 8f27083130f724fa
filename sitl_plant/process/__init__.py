"""The SITL plant process (usv-plant): core.py holds PlantCore (hulls, held commands, timeouts,
payload validation; no transport), cli.py the zenoh session, pacing, liveliness and MCAP."""
