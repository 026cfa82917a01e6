"""ros2 launch prpd_bringup sim_hardware.launch.py [policy:=FILE] [params_file:=FILE]: the 'sim-hardware' node set."""

from prpd_bringup.launch_sets import generate


def generate_launch_description():
    return generate("sim-hardware")
