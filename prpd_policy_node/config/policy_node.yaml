# prpd_policy: the trainer's policy behind the safety filter; prpd_ur5e_bridge: targets -> UR5e joints.
prpd_policy:
  ros__parameters:
    policy: ""                   # policy file from `prpd train` (or builtin:scripted)
    trigger: timer               # timer (every agent_dt, the rig) | on_input (the sim's lockstep)
    agent_dt: 0.1
    input_timeout: 0.5           # hold when an input is older than this [s]
    future_tolerance: 0.05       # refuse poses stamped further ahead of the node clock [s]
    speed_scaling_topic: /speed_scaling_state_broadcaster/speed_scaling
    require_speed_scaling: false # the rig: true (hold until the UR driver's speed scaling arrives)
    require_program_running: false  # the rig: true (hold unless /io_and_status_controller/robot_program_running)
    action_max: [0.02, 0.02, 0.02, 0.1]
    rock_limit: 0.5              # |rock x|, |rock y| above this [m]: outside the tray, rejected
    enabled: false               # wait for /prpd/enable
    integrate_from: measured     # measured (bucket pose + action, as the batched env) | target
prpd_ur5e_bridge:
  ros__parameters:
    tray_in_base: [0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0]   # calibrate on the rig
    tool_offset: [0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]     # bucket tine root in tool0
    move_time: 0.1
    max_joint_step: 0.5
    max_joint_speed: [3.14159, 3.14159, 3.14159, 3.14159, 3.14159, 3.14159]  # UR5e, ur_description joint_limits.yaml
    max_move_time: 0.5           # a move the speed limits slow beyond this is refused [s]
