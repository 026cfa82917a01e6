"""The nodes over real DDS (own ROS_DOMAIN_ID, localhost discovery): sim + policy round trip in both
chains, perception on synthetic inputs, the UR5e bridge, and the policy node's safety under bad input."""

import json
import math
import time

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, WrenchStamped
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, String
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

from prpd_core.contract import ACTION_MAX, WORKSPACE
from prpd_core.ros import msgs
from prpd_core.ros.kinematics import JOINT_NAMES, BucketKinematics
from prpd_core.ros.synthetic_camera import D435_640, render
from prpd_core.ros.topics import TOPICS

from .conftest import params, wait_for

AMAX = ACTION_MAX.astype(float) + 1e-9


def call(node, srv_type, name, request, timeout=10.0):
    client = node.create_client(srv_type, name)
    assert client.wait_for_service(timeout_sec=timeout), f"{name} not available"
    future = client.call_async(request)
    assert wait_for(future.done, timeout)
    return future.result()


def collect(node, msg_type, topic, depth=100):
    got = []
    node.create_subscription(msg_type, topic, got.append, depth)
    return got


def run_one_episode(ros, probe, timeout=60.0):
    events = collect(probe, String, TOPICS["episode"])
    targets = collect(probe, PoseStamped, TOPICS["bucket_target"], 200)
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=False)).success
    resp = call(probe, Trigger, TOPICS["reset"], Trigger.Request())
    assert resp.success
    episode = int(resp.message.split()[1])
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=True)).success

    def ended():
        return [e for e in map(lambda m: json.loads(m.data), list(events)) if e["event"] == "end"
                and e["episode"] == episode]

    assert wait_for(ended, timeout), "no end event"
    poses = np.array([msgs.msg_pose4(t) for t in targets])
    assert len(poses) >= 128
    assert all(WORKSPACE.contains(p) for p in poses)
    assert np.all(np.abs(np.diff(poses, axis=0)) <= AMAX + 1e-6)  # float32 observations
    return ended()[0]


def test_sim_and_policy_round_trip_processed(ros):
    from prpd_policy_node.policy_node import PolicyNode
    from prpd_sim_node.sim_node import SimNode

    ros.add(SimNode(context=ros.context, parameter_overrides=params(env="toy", mode="lockstep")))
    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:scoop", trigger="on_input", use_sim_time=True)))
    probe = ros.node("probe")
    clocks = collect(probe, __import__("rosgraph_msgs.msg").msg.Clock, TOPICS["clock"])
    end = run_one_episode(ros, probe)
    assert end["steps"] == 128 and end["success"] is True
    assert len(clocks) > 100


def test_sim_and_policy_round_trip_hardware_chain(ros):
    from prpd_perception.bucket_state_node import BucketStateNode
    from prpd_perception.force_detector_node import ForceDetectorNode
    from prpd_policy_node.policy_node import PolicyNode
    from prpd_policy_node.ur5e_bridge_node import Ur5eBridge
    from prpd_sim_node.sim_node import SimNode

    sim_time = params(use_sim_time=True)
    ros.add(SimNode(context=ros.context, parameter_overrides=params(env="toy", chain="hardware")))
    ros.add(Ur5eBridge(context=ros.context, parameter_overrides=sim_time))
    ros.add(BucketStateNode(context=ros.context, parameter_overrides=sim_time))
    ros.add(ForceDetectorNode(context=ros.context, parameter_overrides=sim_time))
    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:scoop", trigger="on_input", use_sim_time=True)))
    probe = ros.node("probe")
    joints = collect(probe, JointState, TOPICS["joint_states"], 300)
    trajs = collect(probe, JointTrajectory, TOPICS["joint_trajectory"], 300)
    end = run_one_episode(ros, probe)
    assert end["steps"] == 128 and end["success"] is True
    assert len(joints) >= 128 and len(trajs) >= 128
    assert list(trajs[0].joint_names) == list(JOINT_NAMES)


def test_policy_node_never_leaves_workspace_or_exceeds_step(ros):
    from prpd_policy_node.policy_node import PolicyNode

    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:constant:1,-1,1,-1", trigger="timer", agent_dt=0.02, input_timeout=0.15,
        integrate_from="target")))
    probe = ros.node("probe")
    pub_rock = probe.create_publisher(PoseStamped, TOPICS["rock_pose"], 10)
    pub_flag = probe.create_publisher(Bool, TOPICS["rock_in_bucket"], 10)
    pub_bucket = probe.create_publisher(PoseStamped, TOPICS["bucket_pose"], 10)
    pub_estop = probe.create_publisher(Bool, TOPICS["estop"], 10)
    targets = collect(probe, PoseStamped, TOPICS["bucket_target"], 1000)
    status = collect(probe, String, TOPICS["policy_status"], 1000)
    assert wait_for(lambda: pub_bucket.get_subscription_count() > 0 and pub_rock.get_subscription_count() > 0
                    and pub_flag.get_subscription_count() > 0)

    def now():
        return probe.get_clock().now()

    def feed(bucket=(0.0, 0.0, 0.1, 0.0), rock=(0.05, 0.0, 0.0, 0.0), frame="tray", age=0.0):
        stamp = (now() - __import__("rclpy").duration.Duration(seconds=age)).to_msg()
        pub_flag.publish(Bool(data=False))
        pub_rock.publish(msgs.pose4_msg(rock, stamp, frame))
        pub_bucket.publish(msgs.pose4_msg(bucket, stamp, frame))

    feed()
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=True)).success
    rng = np.random.default_rng(0)
    t_end = time.monotonic() + 4.0
    phase_counts = {"ok": 0}
    while time.monotonic() < t_end:
        k = rng.integers(6)
        if k == 0:
            feed(bucket=(math.nan, 0.0, 0.1, 0.0))
        elif k == 1:
            feed(rock=(math.inf, 0.0, 0.0, 0.0))
        elif k == 2:
            feed(age=1.0)  # stale
        elif k == 3:
            feed(frame="base_link")
        elif k == 4:
            feed(bucket=tuple(rng.uniform(np.array(WORKSPACE.low) - 0.2, np.array(WORKSPACE.high) + 0.2)),
                 rock=(0.9, -0.9, 0.0, 0.0))
        else:
            feed()
            phase_counts["ok"] += 1
        time.sleep(0.01)
    # stop feeding: the node must hold
    time.sleep(0.4)
    n_before = len(targets)
    time.sleep(0.2)
    pub_estop.publish(Bool(data=True))
    time.sleep(0.2)
    n_estop = len(targets)
    time.sleep(0.3)
    assert len(targets) == n_estop  # nothing after the e-stop
    poses = np.array([msgs.msg_pose4(t) for t in targets])
    assert len(poses) > 20
    assert all(WORKSPACE.contains(p) for p in poses), "a target left the workspace"
    assert np.all(np.abs(np.diff(poses, axis=0)) <= AMAX), "a step above the limit"
    assert np.allclose(poses[n_before - 1:n_estop], poses[n_before - 1])  # held while inputs were stale
    reasons = " ".join(json.loads(s.data)["reason"] for s in status)
    assert "stale" in reasons and "not finite" in reasons and "frame" in reasons and "e-stop" in reasons
    assert not call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=True)).success  # e-stop latched


def test_force_detector_and_bucket_state_nodes(ros):
    from prpd_perception.bucket_state_node import BucketStateNode
    from prpd_perception.force_detector_node import ForceDetectorNode

    ros.add(ForceDetectorNode(context=ros.context, parameter_overrides=params(on_threshold=3.0, off_threshold=1.5)))
    ros.add(BucketStateNode(context=ros.context))
    probe = ros.node("probe")
    flags = collect(probe, Bool, TOPICS["rock_in_bucket"])
    poses = collect(probe, PoseStamped, TOPICS["bucket_pose"])
    pub_w = probe.create_publisher(WrenchStamped, TOPICS["wrench"], 10)
    pub_j = probe.create_publisher(JointState, TOPICS["joint_states"], 10)
    assert wait_for(lambda: pub_w.get_subscription_count() > 0 and pub_j.get_subscription_count() > 0)
    forces = [0.0, 2.9, 3.1, 2.0, 1.6, 1.4, 2.9, 3.2, 0.0]
    for f in forces:
        pub_w.publish(msgs.wrench_msg((0.0, 0.0, f), probe.get_clock().now().to_msg()))
        time.sleep(0.01)
    assert wait_for(lambda: len(flags) == len(forces))
    assert [m.data for m in flags] == [False, False, True, True, True, False, False, True, False]

    kin = BucketKinematics()
    q = kin.home([0.05, -0.02, 0.07, -0.3])
    names = list(reversed(JOINT_NAMES))  # the driver may order joints differently
    pub_j.publish(msgs.joint_state_msg(names, list(reversed(q)), msgs.sec_to_stamp(5.0)))
    assert wait_for(lambda: len(poses) == 1)
    assert np.allclose(msgs.msg_pose4(poses[0]), [0.05, -0.02, 0.07, -0.3], atol=1e-7)
    assert poses[0].header.frame_id == "tray" and msgs.stamp_to_sec(poses[0].header.stamp) == 5.0


def test_rock_detector_node_on_synthetic_images(ros):
    from prpd_perception.rock_detector_node import RockDetectorNode

    ros.add(RockDetectorNode(context=ros.context))
    probe = ros.node("probe")
    poses = collect(probe, PoseStamped, TOPICS["rock_pose"])
    qos = __import__("rclpy").qos.qos_profile_sensor_data
    pub_c = probe.create_publisher(Image, TOPICS["color_image"], qos)
    pub_d = probe.create_publisher(Image, TOPICS["depth_image"], qos)
    pub_i = probe.create_publisher(CameraInfo, TOPICS["color_info"], qos)
    assert wait_for(lambda: min(p.get_subscription_count() for p in (pub_c, pub_d, pub_i)) > 0)
    cases = [((0.06, -0.04, 0.012), 0.0), ((-0.08, 0.05, 0.03), 0.4)]
    for center, pitch in cases:
        rgb, depth = render(center, pitch, (0.045, 0.03, 0.006))
        n = len(poses)
        for _ in range(20):  # best effort: repeat until one detection arrives
            stamp = probe.get_clock().now().to_msg()
            pub_i.publish(msgs.camera_info_msg(D435_640, stamp))
            pub_c.publish(msgs.rgb_image_msg(rgb, stamp))
            pub_d.publish(msgs.depth_image_msg(depth, stamp))
            if wait_for(lambda n=n: len(poses) > n, 0.5):
                break
        assert len(poses) > n
        got = msgs.msg_pose4(poses[-1])
        assert abs(got[0] - center[0]) < 3e-3 and abs(got[1] - center[1]) < 3e-3
        assert abs(got[3] - pitch) < math.radians(2.0)
        assert poses[-1].header.frame_id == "tray"


def test_ur5e_bridge_node(ros):
    from prpd_policy_node.ur5e_bridge_node import Ur5eBridge

    bridge = ros.add(Ur5eBridge(context=ros.context))
    probe = ros.node("probe")
    trajs = collect(probe, JointTrajectory, TOPICS["joint_trajectory"])
    pub_j = probe.create_publisher(JointState, TOPICS["joint_states"], 10)
    pub_t = probe.create_publisher(PoseStamped, TOPICS["bucket_target"], 10)
    assert wait_for(lambda: pub_j.get_subscription_count() > 0 and pub_t.get_subscription_count() > 0)
    kin = BucketKinematics()
    q0 = kin.home([0.0, 0.0, 0.1, 0.0])
    pub_j.publish(msgs.joint_state_msg(JOINT_NAMES, q0, probe.get_clock().now().to_msg()))
    assert wait_for(lambda: bridge.q is not None)
    target = [0.01, -0.015, 0.09, -0.05]
    pub_t.publish(msgs.pose4_msg(target, probe.get_clock().now().to_msg()))
    assert wait_for(lambda: len(trajs) == 1)
    q = np.array(trajs[0].points[0].positions)
    assert np.abs(kin.forward(q) - target).max() < 1e-6
    assert np.abs(q - q0).max() < 0.5  # the nearest solution, not another branch
    for bad in ([3.0, 0.0, 0.1, 0.0], [math.nan, 0, 0.1, 0]):
        pub_t.publish(msgs.pose4_msg(bad, probe.get_clock().now().to_msg()))
    time.sleep(0.3)
    assert len(trajs) == 1 and bridge.refused == 2


@pytest.mark.parametrize("bad", ["builtin:nope", "/no/such/policy.npz"])
def test_policy_node_refuses_bad_policy(ros, bad):
    from prpd_policy_node.policy_node import PolicyNode

    from prpd_core.errors import PrpdError

    with pytest.raises(PrpdError):
        PolicyNode(context=ros.context, parameter_overrides=params(policy=bad))
