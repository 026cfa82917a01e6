"""PRPD: variable-resolution excavation simulator, PRPD trainer and ROS 2 bridge (plain Python core)."""

__version__ = "0.1.0"
