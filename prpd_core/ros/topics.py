"""Topic and service names of docs/contract.md, one place for every node and the recorder."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

EVENT_QOS = QoSProfile(
    depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
"""/prpd/episode: reliable and latched (the last 50 events reach a late subscriber)."""
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""The QoS of ``LATCHED_TOPICS``: /io_and_status_controller/robot_program_running as ur_robot_driver
publishes it, on change, latched."""
CAMERA_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
"""realsense2_camera's image and camera_info QoS (``color_qos`` / ``depth_qos`` default SYSTEM_DEFAULT: reliable
under Fast DDS); best-effort subscribers match it too."""

TOPICS: dict[str, str] = {
    "clock": "/clock",
    "rock_pose": "/prpd/rock_pose",
    "rock_in_bucket": "/prpd/rock_in_bucket",
    "rock_detection": "/prpd/rock_detection",
    "bucket_pose": "/prpd/bucket_pose",
    "bucket_target": "/prpd/bucket_target",
    "episode": "/prpd/episode",
    "estop": "/prpd/estop",
    "policy_status": "/prpd/policy_status",
    "joint_states": "/joint_states",
    "joint_trajectory": "/scaled_joint_trajectory_controller/joint_trajectory",
    "color_image": "/camera/camera/color/image_raw",
    "color_info": "/camera/camera/color/camera_info",
    "depth_image": "/camera/camera/aligned_depth_to_color/image_raw",
    "wrench": "/robotiq_force_torque_sensor_broadcaster/wrench",
    "speed_scaling": "/speed_scaling_state_broadcaster/speed_scaling",
    "program_running": "/io_and_status_controller/robot_program_running",
    "reset": "/prpd/reset",
    "enable": "/prpd/enable",
}

LATCHED_TOPICS = frozenset({TOPICS["program_running"]})
"""Published on change with LATCHED_QOS: a subscriber (and each new bag) starts from the last value."""

CONTRACT_TOPICS: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/prpd/rock_pose": "geometry_msgs/msg/PoseStamped",
    "/prpd/rock_in_bucket": "std_msgs/msg/Bool",
    "/prpd/bucket_pose": "geometry_msgs/msg/PoseStamped",
    "/prpd/bucket_target": "geometry_msgs/msg/PoseStamped",
    "/prpd/episode": "std_msgs/msg/String",
    "/prpd/estop": "std_msgs/msg/Bool",
    "/prpd/policy_status": "std_msgs/msg/String",
}
"""Recorded in every trial bag."""

RIG_TOPICS: dict[str, str] = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/scaled_joint_trajectory_controller/joint_trajectory": "trajectory_msgs/msg/JointTrajectory",
    "/robotiq_force_torque_sensor_broadcaster/wrench": "geometry_msgs/msg/WrenchStamped",
    "/camera/camera/color/camera_info": "sensor_msgs/msg/CameraInfo",
    "/camera/camera/color/image_raw": "sensor_msgs/msg/Image",
    "/camera/camera/aligned_depth_to_color/image_raw": "sensor_msgs/msg/Image",
    "/speed_scaling_state_broadcaster/speed_scaling": "std_msgs/msg/Float64",
    "/io_and_status_controller/robot_program_running": "std_msgs/msg/Bool",
    "/prpd/rock_detection": "std_msgs/msg/String",
}
"""Also recorded in hardware-chain and rig trials: the drivers' topics and the rock detector's judgement."""
