# `prpd ros up sim` / `ros2 launch prpd_bringup sim.launch.py`: the simulator in real time with the policy
# node on its clock, episodes back to back. Give your policy file with --policy (default: the scripted scoop).
prpd_sim:
  ros__parameters:
    resolution_mm: 50.0
    dr_profile: nominal
    mode: realtime
    chain: processed
    auto_reset: true
prpd_policy:
  ros__parameters:
    policy: builtin:scripted
    trigger: timer
    use_sim_time: true
    enabled: true
