"""ROS 2 side of PRPD, as plain modules the thin rclpy nodes call.

ROS-free (testable without DDS): ``geometry`` (poses, pitch, the 7-number transforms), ``kinematics``
(UR5e FK/IK + bucket tool offset + tray placement), ``safety`` (the policy node's filter),
``rock_detector`` / ``force_detector`` (perception maths), ``policies`` (policy-file loading and
built-in test policies), ``sim_session`` (one simulator environment as episodes), ``camera_emulation``
(the RealSense images of the hardware chain), ``launcher``
(process sets for ``prpd ros up``). Thin over rclpy: ``msgs`` (message conversions), ``bag_recorder``
(rosbags writer fed by raw subscriptions), ``trial_runner`` (sim-in-the-loop and rig evaluation).
"""
