"""ros2 launch prpd_bringup sim.launch.py [policy:=FILE] [params_file:=FILE]: the 'sim' node set."""

from prpd_bringup.launch_sets import generate


def generate_launch_description():
    return generate("sim")
