# PRPD ROS 2 image for the rig: the official ROS 2 Jazzy image + the UR and RealSense drivers (apt) + prpd_core
# and our three ament_python packages built with colcon. One image serves every service of compose.yaml.
#   docker build -f docker/Dockerfile -t prpd-rig .          (from the repository root)
#   (or with BuildKit and the host network, as docker/sim_image.sh builds the sim image: docker build --network host)
# Not built on the development machine: Docker runs there (docker/sim_image.sh builds and runs the simulation
# image, docker/Dockerfile.sim), but this image needs the ROS 2 apt repository and the ros:jazzy-ros-base
# image, and that machine reaches only package registries (PyPI, Debian's archive). Build it the same way
# where both are reachable (docs/ros.md, "Docker images"). Not part of CI.
FROM ros:jazzy-ros-base

SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ENV DEBIAN_FRONTEND=noninteractive \
    RMW_IMPLEMENTATION=rmw_fastrtps_cpp \
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
    PYTHONUNBUFFERED=1

# Drivers of the rig: ur_robot_driver (+ controllers), realsense2_camera; colcon and venv tooling.
RUN apt-get update && apt-get install -y --no-install-recommends \
        git python3-venv python3-pip python3-colcon-common-extensions \
        ros-jazzy-rmw-fastrtps-cpp ros-jazzy-ur ros-jazzy-realsense2-camera \
        ros-jazzy-ros2-control ros-jazzy-ros2-controllers \
    && rm -rf /var/lib/apt/lists/*

# Robotiq FT 300: a ros2_control driver that publishes /robotiq_force_torque_sensor_broadcaster/wrench is not
# packaged for Jazzy; give its git URL (and ref) at build time to build it into /opt/ft_ws.
ARG FT_DRIVER_REPO=""
ARG FT_DRIVER_REF="main"
RUN if [ -n "$FT_DRIVER_REPO" ]; then \
        mkdir -p /opt/ft_ws/src && git clone --depth 1 -b "$FT_DRIVER_REF" "$FT_DRIVER_REPO" /opt/ft_ws/src/ft_driver \
        && source /opt/ros/jazzy/setup.bash && apt-get update \
        && rosdep install --from-paths /opt/ft_ws/src --ignore-src -r -y && rm -rf /var/lib/apt/lists/* \
        && cd /opt/ft_ws && colcon build --cmake-args -DCMAKE_BUILD_TYPE=Release; \
    fi

# prpd_core's own dependencies in a venv that also sees the distro's rclpy (system site packages): the
# ros-jazzy-* PyPI wheels of requirements.txt are left out, the distro provides ROS here.
WORKDIR /opt/prpd
COPY requirements.txt pyproject.toml ./
RUN python3 -m venv --system-site-packages /opt/prpd/venv \
    && /opt/prpd/venv/bin/pip install --no-cache-dir "pip<26" "setuptools<80" wheel \
    && grep -v -E '^(ros-jazzy-|torch==|pytest|ruff)' requirements.txt > /tmp/requirements-rig.txt \
    && /opt/prpd/venv/bin/pip install --no-cache-dir --index-url https://download.pytorch.org/whl/cpu \
        "$(grep '^torch==' requirements.txt)" \
    && /opt/prpd/venv/bin/pip install --no-cache-dir -r /tmp/requirements-rig.txt
COPY prpd_core ./prpd_core
COPY prpd_sim_node ./prpd_sim_node
COPY prpd_perception ./prpd_perception
COPY prpd_policy_node ./prpd_policy_node
COPY ros_ws/src/prpd_bringup ./ros_ws/src/prpd_bringup
RUN /opt/prpd/venv/bin/pip install --no-cache-dir --no-deps --no-build-isolation -e . \
    && cd ros_ws/src && ln -sfn ../../prpd_sim_node prpd_sim_node && ln -sfn ../../prpd_perception prpd_perception \
    && ln -sfn ../../prpd_policy_node prpd_policy_node

# colcon build of prpd_sim_node, prpd_perception, prpd_policy_node, prpd_bringup (ament_python).
RUN source /opt/ros/jazzy/setup.bash && cd ros_ws && colcon build --base-paths src

# The colcon-installed executables run with the distro's python3 (same 3.12 as the venv): give them the
# venv's packages; the venv's bin first on PATH for `prpd`.
ENV PATH=/opt/prpd/venv/bin:$PATH \
    PYTHONPATH=/opt/prpd/venv/lib/python3.12/site-packages \
    FASTRTPS_DEFAULT_PROFILES_FILE=/opt/prpd/prpd_core/ros/fastdds_localhost.xml
COPY docker/entrypoint.sh /entrypoint.sh
RUN chmod +x /entrypoint.sh
ENTRYPOINT ["/entrypoint.sh"]
CMD ["ros2", "launch", "prpd_bringup", "rig.launch.py"]
