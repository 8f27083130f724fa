"""What runs onboard: the formation control law (autopilot.control) and, later, the process shell."""

__version__ = "0.1.0"
