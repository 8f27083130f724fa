"""The sea and the hulls for SITL, in three rooms over two shared modules:

    physics/     hull dynamics, eq. (1) + RK4, and the environment loads (paper, waves, wind,
                 current); pure functions of (t, x, u, params), no transport, no clocks
    process/     the plant process (usv-plant): PlantCore (hulls + held commands + validation)
                 and the zenoh / MCAP shell around it
    study/       offline studies (usv-sim): the in-process simulator, one-run jobs, the paper
                 reproduction, its report and figures
    scenario.py  scenario TOML -> validated Scenario (shared by process/ and study/; files in scenarios/)
    metrics.py   the metrics.json schema (shared by study/ and gcs_tools)

Arrows run down only: study/ and process/ import scenario.py, metrics.py, physics/ and
autopilot (control law, messages); physics/ imports nothing of the package above it.
"""
