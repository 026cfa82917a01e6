"""The PRPD simulation node: one simulated excavation environment behind the rig's topics."""
