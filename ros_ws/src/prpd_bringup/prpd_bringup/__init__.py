"""Launch files and parameter sets of the PRPD node system (see docs/ros.md)."""
