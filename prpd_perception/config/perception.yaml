# Rig perception: RealSense -> rock pose, FT 300 -> rock-in-bucket, joint states -> bucket pose.
prpd_rock_detector:
  ros__parameters:
    hsv_low: [100, 120, 50]      # OpenCV HSV range of the rock's colour
    hsv_high: [130, 255, 255]
    camera_in_tray: [0.0, 0.0, 0.6, 1.0, 0.0, 0.0, 0.0]  # camera_color_optical_frame in tray
    min_area_px: 30
    depth_scale: 0.001
    max_pair_dt: 0.02
    hold_last_s: 1.0             # re-publish the last good estimate while the rock is hidden [s]
    occluded_inside: 0.02        # more of the rock's silhouette than this under the tines: keep the last estimate
prpd_force_detector:
  ros__parameters:
    on_threshold: 3.0            # [N]
    off_threshold: 1.5           # [N], below on_threshold (hysteresis)
    axis: z
    sign: 1.0
    tare: 0.0
    tare_samples: 0
prpd_bucket_state:
  ros__parameters:
    tray_in_base: [0.0, -0.5, 0.0, 0.0, 0.0, 0.0, 1.0]
    tool_offset: [0.0, 0.0, 0.2, 1.0, 0.0, 0.0, 0.0]
