# `prpd ros up sim-hardware`: the simulator emulates the rig (joint states, FT wrench, RealSense images) and
# the rig's own bridge and perception nodes run on it, on the sim's clock.
prpd_sim:
  ros__parameters:
    resolution_mm: 50.0
    dr_profile: nominal
    mode: realtime
    chain: hardware
    rock_source: camera
    camera_renderer: scene
    auto_reset: true
prpd_policy:
  ros__parameters:
    policy: builtin:scripted
    trigger: timer
    use_sim_time: true
    enabled: true
prpd_ur5e_bridge:
  ros__parameters:
    use_sim_time: true
prpd_rock_detector:
  ros__parameters:
    use_sim_time: true
    hold_last_s: -1.0            # keep the last detection while the bucket hides the rock
prpd_force_detector:
  ros__parameters:
    use_sim_time: true
prpd_bucket_state:
  ros__parameters:
    use_sim_time: true
