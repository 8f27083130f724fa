"""Physics of the simulated hulls: eq. (1) vectorized over N hulls (hull.py) and the environment
loads W (environment/). Pure: a right-hand side plus an integrator, no I/O, no clocks.
Sensing and actuation models (sensor noise, thruster lag) belong here too."""
