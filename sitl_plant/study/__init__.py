"""Offline studies (usv-sim): simulator.py (the in-process closed loop), runner.py (one job end to
end), plan.py + reproduce.py + report.py (the paper reproduction -> REPORT.md), figures.py,
cli.py. Depends on sitl_plant.physics, sitl_plant.scenario / metrics and autopilot.control,
never the other way round. Robustness studies and batch runs belong here."""
