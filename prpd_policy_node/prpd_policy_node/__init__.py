"""The PRPD policy node and the UR5e bridge."""
