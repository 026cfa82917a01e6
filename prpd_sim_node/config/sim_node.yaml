# prpd_sim: one environment of the batched simulator behind the contract's topics (docs/ros.md).
prpd_sim:
  ros__parameters:
    env: excavation
    resolution_mm: 50.0          # simulation resolution Δ [mm]
    dr_profile: nominal          # nominal | paper
    backend: newton
    seed: 0
    mode: lockstep               # lockstep (one agent step per command) | realtime (timer at agent_dt)
    chain: processed             # processed (/prpd/* topics) | hardware (emulated rig topics)
    agent_dt: 0.1
    republish_period: 0.25       # lockstep: re-send the waiting observation [s wall]
    auto_reset: false
    tray_in_base: [0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0]
    tool_offset: [0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]
    rock_mass: 1.0               # hardware chain: weight behind the emulated wrench [kg]
    wrench_noise: 0.0
    wrench_frame: tool0
    rock_source: camera          # hardware chain: camera (emulated RealSense) | direct (/prpd/rock_pose)
    camera_renderer: scene       # scene (pybullet TinyRenderer of the whole scene) | standin (one ellipsoid)
    camera_preset: d435_320
    camera_in_tray: [0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0]
    depth_noise_mm: 0.0
