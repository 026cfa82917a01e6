#!/bin/bash
# Source ROS, the optional FT-driver workspace and our workspace, then run the command.
set -e
source /opt/ros/jazzy/setup.bash
if [ -f /opt/ft_ws/install/setup.bash ]; then source /opt/ft_ws/install/setup.bash; fi
source /opt/prpd/ros_ws/install/setup.bash
exec "$@"
