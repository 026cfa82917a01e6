# Rig calibration for docker/compose.yaml (a copy of ros_ws/src/prpd_bringup/config/rig.yaml: edit this one).
# tray_in_base, tool_offset (bucket in tool0) and camera_in_tray come from the rig calibration.
prpd_policy:
  ros__parameters:
    policy: ""                   # required: --policy FILE
    trigger: timer
    agent_dt: 0.1
    input_timeout: 0.5
    future_tolerance: 0.05       # poses stamped further ahead of this machine's clock are refused
    require_speed_scaling: true  # hold until ur_robot_driver's speed scaling arrives; stretch below 100 %
    require_program_running: true
    enabled: false
prpd_ur5e_bridge:
  ros__parameters:
    tray_in_base: [0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0]
    tool_offset: [0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]
    move_time: 0.1
    max_joint_step: 0.5
    max_joint_speed: [3.14159, 3.14159, 3.14159, 3.14159, 3.14159, 3.14159]  # ur_description ur5e joint_limits.yaml
    max_move_time: 0.5           # slower than this at the speed limits: refused
prpd_rock_detector:
  ros__parameters:
    camera_in_tray: [0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0]
    hsv_low: [100, 120, 50]
    hsv_high: [130, 255, 255]
prpd_force_detector:
  ros__parameters:
    on_threshold: 3.0
    off_threshold: 1.5
    axis: z
    sign: -1.0                   # the FT 300 reads the rock's weight as -z in its frame (check on the rig)
    tare_samples: 50             # empty bucket at start-up
prpd_bucket_state:
  ros__parameters:
    tray_in_base: [0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0]
    tool_offset: [0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]
