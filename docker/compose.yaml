# The rig: UR5e driver, RealSense camera, Robotiq FT 300, and the PRPD nodes, all from docker/Dockerfile.
#   ROBOT_IP=192.168.1.102 POLICY=policy.npz docker compose -f docker/compose.yaml up
#   docker compose -f docker/compose.yaml run --rm eval     (the paper's 20-trial protocol, interactive)
# The image (docker/Dockerfile) is built where the ROS 2 apt repository is reachable: not on the development
# machine, which runs only the simulation image (docker/sim_image.sh; docs/ros.md, "Docker images").
# Host network + host IPC: every container shares localhost discovery and Fast DDS shared memory
# (the project's profile, 16 MB segments, so 640x480 images stay on shared memory).
x-ros: &ros
  image: prpd-rig
  build:
    context: ..
    dockerfile: docker/Dockerfile
  network_mode: host
  ipc: host
  restart: "no"
  environment:
    ROS_DOMAIN_ID: ${ROS_DOMAIN_ID:-42}
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
    RMW_IMPLEMENTATION: rmw_fastrtps_cpp
    FASTRTPS_DEFAULT_PROFILES_FILE: /opt/prpd/prpd_core/ros/fastdds_localhost.xml

services:
  ur_driver:  # /joint_states, /scaled_joint_trajectory_controller/joint_trajectory
    <<: *ros
    command: >-
      ros2 launch ur_robot_driver ur_control.launch.py ur_type:=ur5e robot_ip:=${ROBOT_IP:?set ROBOT_IP}
      launch_rviz:=false initial_joint_controller:=scaled_joint_trajectory_controller

  camera:  # /camera/camera/color/image_raw, .../color/camera_info, .../aligned_depth_to_color/image_raw
    <<: *ros
    privileged: true  # USB access for the RealSense
    volumes:
      - /dev:/dev
    command: >-
      ros2 launch realsense2_camera rs_launch.py align_depth.enable:=true
      rgb_camera.color_profile:=640,480,30 depth_module.depth_profile:=640,480,30

  ft_sensor:  # /robotiq_force_torque_sensor_broadcaster/wrench (build the image with FT_DRIVER_REPO)
    <<: *ros
    privileged: true  # the FT 300's USB-serial adapter
    volumes:
      - /dev:/dev
    command: ${FT_SENSOR_COMMAND:?set FT_SENSOR_COMMAND, the launch command of your FT 300 driver}

  prpd:  # policy node (waits for /prpd/enable), UR5e bridge, rock / force detectors, bucket state
    <<: *ros
    depends_on: [ur_driver, camera, ft_sensor]
    volumes:
      - ../policies:/policies:ro
      - ./rig.yaml:/config/rig.yaml:ro
    command: >-
      ros2 launch prpd_bringup rig.launch.py policy:=/policies/${POLICY:?set POLICY, a file in policies/}
      params_file:=/config/rig.yaml

  eval:  # `prpd ros eval --rig`: starts the prpd nodes itself, prompts the operator; bags in ../bags
    <<: *ros
    profiles: [eval]
    depends_on: [ur_driver, camera, ft_sensor]
    stdin_open: true
    tty: true
    volumes:
      - ../policies:/policies:ro
      - ../bags:/bags
      - ./rig.yaml:/config/rig.yaml:ro
    working_dir: /opt/prpd
    command: >-
      prpd ros eval --rig --policy ${POLICIES:?set POLICIES, comma-separated files under /policies}
      --bags /bags/${ROCK:-rock} --rock ${ROCK:-rock} --params /config/rig.yaml
