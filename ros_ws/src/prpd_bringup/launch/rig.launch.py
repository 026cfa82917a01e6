"""ros2 launch prpd_bringup rig.launch.py [policy:=FILE] [params_file:=FILE]: the 'rig' node set."""

from prpd_bringup.launch_sets import generate


def generate_launch_description():
    return generate("rig")
