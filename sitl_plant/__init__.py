"""The sea and the hulls for SITL: hull dynamics (1), environment loads, virtual-leader paths,
the in-process simulator (usv-sim) and, later, the plant process."""
