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

from prpd_core.camera_model import D435_COLOR_640
from prpd_core.contract import ACTION_MAX, WORKSPACE
from prpd_core.render.synthetic_camera import render
from prpd_core.robot.kinematics import JOINT_NAMES, BucketKinematics
from prpd_core.ros import msgs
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


SIM = {"env": "excavation", "resolution_mm": 70.0, "dr_profile": "nominal", "seed": 3}
"""The real simulator (Newton, CPU) at its coarsest Δ: about 10 s per episode."""


def run_direct(policy_spec: str) -> list[dict]:
    """The first episode without ROS: SimSession + the policy + the contract's target rule; its events."""
    from prpd_core.contract import WORKSPACE as WS
    from prpd_core.robot import policies
    from prpd_core.sim.session import SimSession, make_env

    env = make_env(SIM["env"], SIM["resolution_mm"], SIM["dr_profile"], "newton", SIM["seed"])
    session = SimSession(env, SIM["resolution_mm"], SIM["dr_profile"], SIM["seed"])
    out = session.reset()
    policy = policies.load(policy_spec)
    amax = ACTION_MAX.astype(np.float64)
    steps = []
    while not out.done:
        a = np.clip(np.asarray(policy(out.obs), dtype=np.float64), -1, 1)
        out = session.step(WS.clamp(out.obs[4:8].astype(np.float64) + a * amax))
        steps.append(out.events[0])
    env.close()
    return steps


@pytest.fixture(scope="module")
def direct_episode():
    """The scripted scoop's first episode without ROS."""
    return run_direct("builtin:scripted")


def run_one_episode(probe, timeout=120.0):
    """Reset, enable, wait for the end event; returns (events of the episode, published targets)."""
    events = collect(probe, String, TOPICS["episode"], 500)
    targets = collect(probe, PoseStamped, TOPICS["bucket_target"], 500)
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=False)).success
    resp = call(probe, Trigger, TOPICS["reset"], Trigger.Request(), timeout=60.0)
    assert resp.success
    episode = int(resp.message.split()[1])
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=True)).success

    def mine():
        return [e for e in (json.loads(m.data) for m in list(events)) if e.get("episode") == episode]

    assert wait_for(lambda: any(e["event"] == "end" for e in mine()), timeout), "no end event"
    poses = np.array([msgs.msg_pose4(t) for t in targets])
    assert len(poses) >= 128
    assert all(WORKSPACE.contains(p) for p in poses)
    return mine(), poses


def check_steps(evs, poses):
    """Every target one step at most from the bucket pose it was computed from (the previous obs)."""
    steps = [e for e in evs if e["event"] == "step"]
    end = next(e for e in evs if e["event"] == "end")
    assert end["steps"] == 128 and len(steps) == 127  # the 128th step ends the episode
    start = next(e for e in evs if e["event"] == "start")
    buckets = np.array([start["obs"][4:8]] + [e["obs"][4:8] for e in steps])
    assert np.all(np.abs(poses[:128] - buckets) <= AMAX + 1e-6)
    return steps, end


def test_sim_and_policy_round_trip_processed(ros, direct_episode):
    """Real simulator + policy node over DDS reproduce the direct (no-ROS) episode action for action."""
    from prpd_policy_node.policy_node import PolicyNode
    from prpd_sim_node.sim_node import SimNode
    from rosgraph_msgs.msg import Clock

    ros.add(SimNode(context=ros.context, parameter_overrides=params(**SIM, mode="lockstep")))
    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:scripted", trigger="on_input", use_sim_time=True)))
    probe = ros.node("probe")
    clocks = collect(probe, Clock, TOPICS["clock"], 500)
    evs, poses = run_one_episode(probe)
    steps, end = check_steps(evs, poses)
    assert len(poses) == 128  # lockstep: exactly one target per step
    direct_actions = np.array([e["action"] for e in direct_episode[:-1]])
    assert np.abs(np.array([e["action"] for e in steps]) - direct_actions).max() < 1e-4
    assert end["success"] is direct_episode[-1]["success"] is True  # the oracle lifts this rock
    assert end["return"] == pytest.approx(direct_episode[-1]["return"], abs=1e-3)
    assert len(clocks) >= 128


def test_sim_node_simulates_the_configured_fork(ros):
    """The ``bucket_*`` parameters build the fork, and each episode's start event (so every bag) records it."""
    from prpd_sim_node.sim_node import SimNode

    ros.add(SimNode(context=ros.context, parameter_overrides=params(**SIM, bucket_width=0.12, bucket_tine_count=5)))
    probe = ros.node("probe")
    events = collect(probe, String, TOPICS["episode"], 50)
    assert call(probe, Trigger, TOPICS["reset"], Trigger.Request(), timeout=60.0).success
    assert wait_for(lambda: any(json.loads(m.data)["event"] == "start" for m in list(events)), 30.0)
    start = next(e for e in (json.loads(m.data) for m in events) if e["event"] == "start")
    assert (start["bucket"]["width"], start["bucket"]["tine_count"]) == (0.12, 5)
    assert start["bucket"]["tine_length"] == 0.12  # not given: the default


def test_history_policy_file_round_trip(ros, tmp_path):
    """A policy file whose MLP takes the last 4 observations acts through the node exactly as directly:
    the node feeds one observation per step and the file keeps the history (docs/contract.md)."""
    from prpd_policy_node.policy_node import PolicyNode
    from prpd_sim_node.sim_node import SimNode

    from prpd_core.robot.random_policy import write_random_policy

    path = tmp_path / "history.npz"
    write_random_policy(path, arch="mlp", hidden=(32,), seed=5, obs_history=4)
    direct = run_direct(str(path))
    ros.add(SimNode(context=ros.context, parameter_overrides=params(**SIM, mode="lockstep")))
    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy=str(path), trigger="on_input", use_sim_time=True)))
    evs, poses = run_one_episode(ros.node("probe"))
    steps, _ = check_steps(evs, poses)
    node_actions = np.array([e["action"] for e in steps])
    direct_actions = np.array([e["action"] for e in direct[:-1]])
    assert np.abs(node_actions - direct_actions).max() < 1e-4
    assert np.abs(np.diff(node_actions, axis=0)).max() > 1e-3  # the random network does move the bucket


@pytest.mark.parametrize("renderer", ["scene", "standin"])
def test_sim_and_policy_round_trip_hardware_chain(ros, direct_episode, renderer):
    """The sim emulates the rig (joint states, wrench, RealSense images) and the rig's bridge, bucket-state,
    force and rock detector nodes close the loop; the detector's rock poses match the sim's observation."""
    from prpd_perception.bucket_state_node import BucketStateNode
    from prpd_perception.force_detector_node import ForceDetectorNode
    from prpd_perception.rock_detector_node import RockDetectorNode
    from prpd_policy_node.policy_node import PolicyNode
    from prpd_policy_node.ur5e_bridge_node import Ur5eBridge
    from prpd_sim_node.sim_node import SimNode

    sim_time = params(use_sim_time=True)
    ros.add(SimNode(context=ros.context, parameter_overrides=params(**SIM, chain="hardware",
                                                                    camera_renderer=renderer)))
    for cls in (Ur5eBridge, BucketStateNode, ForceDetectorNode):
        ros.add(cls(context=ros.context, parameter_overrides=sim_time))
    ros.add(RockDetectorNode(context=ros.context, parameter_overrides=params(use_sim_time=True, hold_last_s=-1.0)))
    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:scripted", trigger="on_input", use_sim_time=True)))
    probe = ros.node("probe")
    joints = collect(probe, JointState, TOPICS["joint_states"], 500)
    trajs = collect(probe, JointTrajectory, TOPICS["joint_trajectory"], 500)
    rocks = collect(probe, PoseStamped, TOPICS["rock_pose"], 500)
    infos = collect(probe, CameraInfo, TOPICS["color_info"], __import__("rclpy").qos.qos_profile_sensor_data)
    evs, poses = run_one_episode(probe, timeout=180.0)
    steps, end = check_steps(evs, poses)
    assert len(joints) >= 128 and len(trajs) >= 128 and len(infos) > 0
    assert list(trajs[0].joint_names) == list(JOINT_NAMES)
    # the rock detector saw the rock where the sim's observation puts it
    obs_at = {round(e["sim_time"], 3): (e["obs"], e["rock_in_bucket_true"]) for e in steps}
    matched = [(msgs.msg_pose4(r), *obs_at[round(msgs.stamp_to_sec(r.header.stamp), 3)]) for r in rocks
               if round(msgs.stamp_to_sec(r.header.stamp), 3) in obs_at]
    assert len(matched) >= 100
    err = np.abs([[d[0] - o[0], d[1] - o[1], d[3] - o[2]] for d, o, _ in matched])
    assert err[:, :2].max() < 0.005, err.max(axis=0)
    # pitch: exact for the stand-in; the scene's Δ-cube rock has no principal axis once it tumbles in the bucket
    lying = np.array([not in_bucket for _, _, in_bucket in matched])
    assert err[lying if renderer == "scene" else slice(None), 2].max() < 0.1, err.max(axis=0)
    # the same oracle succeeds through the rig's chain as it does directly
    assert end["success"] == direct_episode[-1]["success"]


@pytest.mark.parametrize("integrate_from", ["target", "measured"])
def test_policy_node_never_leaves_workspace_or_exceeds_step(ros, integrate_from):
    """Fed NaN, inf, stale, wrong-frame and out-of-workspace inputs at random for at least 4 s (longer, up
    to 30 s, until it has published 20 targets and moved), the node's targets stay in the box and within one
    step of the reference (previous target, or an accepted bucket pose)."""
    from prpd_policy_node.policy_node import PolicyNode

    ros.add(PolicyNode(context=ros.context, parameter_overrides=params(
        policy="builtin:constant:1,-1,1,-1", trigger="timer", agent_dt=0.02, input_timeout=0.15,
        integrate_from=integrate_from)))
    probe = ros.node("probe")
    pub_rock = probe.create_publisher(PoseStamped, TOPICS["rock_pose"], 10)
    pub_flag = probe.create_publisher(Bool, TOPICS["rock_in_bucket"], 10)
    pub_bucket = probe.create_publisher(PoseStamped, TOPICS["bucket_pose"], 10)
    pub_estop = probe.create_publisher(Bool, TOPICS["estop"], 10)
    targets = collect(probe, PoseStamped, TOPICS["bucket_target"], 1000)
    status = collect(probe, String, TOPICS["policy_status"], 1000)
    assert wait_for(lambda: pub_bucket.get_subscription_count() > 0 and pub_rock.get_subscription_count() > 0
                    and pub_flag.get_subscription_count() > 0 and pub_estop.get_subscription_count() > 0)

    def now():
        return probe.get_clock().now()

    fed_buckets = []  # every finite bucket pose sent in frame tray (the node may accept it)

    def feed(bucket=(0.0, 0.0, 0.1, 0.0), rock=(0.05, 0.0, 0.0, 0.0), frame="tray", age=0.0):
        stamp = (now() - __import__("rclpy").duration.Duration(seconds=age)).to_msg()
        if frame == "tray" and np.all(np.isfinite(bucket)):
            fed_buckets.append(np.array(bucket))
        pub_flag.publish(Bool(data=False))
        pub_rock.publish(msgs.pose4_msg(rock, stamp, frame))
        pub_bucket.publish(msgs.pose4_msg(bucket, stamp, frame))

    feed()
    assert call(probe, SetBool, TOPICS["enable"], SetBool.Request(data=True)).success
    rng = np.random.default_rng(0)

    def moved_enough() -> bool:
        """Liveness counted in the node's output, not in wall time: on a loaded machine 4 s may hold few ticks."""
        distinct = len(np.unique(np.round([msgs.msg_pose4(t) for t in targets], 6), axis=0)) if targets else 0
        return len(targets) > 20 and distinct > 3

    t_start = time.monotonic()
    while time.monotonic() < t_start + 4.0 or (not moved_enough() and time.monotonic() < t_start + 30.0):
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
        time.sleep(0.01)
    # stop feeding: the node must hold
    time.sleep(0.4)
    n_before = len(targets)
    time.sleep(0.2)
    pub_estop.publish(Bool(data=True))
    # the node reports the e-stop once it has processed it; targets already in flight may still land
    assert wait_for(lambda: any(json.loads(m.data)["state"] == "estop" for m in status), timeout=5.0)
    time.sleep(0.2)
    n_estop = len(targets)
    time.sleep(0.3)
    assert len(targets) == n_estop  # nothing after the e-stop
    poses = np.array([msgs.msg_pose4(t) for t in targets])
    assert len(poses) > 20
    assert all(WORKSPACE.contains(p) for p in poses), "a target left the workspace"
    if integrate_from == "target":
        assert np.all(np.abs(np.diff(poses, axis=0)) <= AMAX), "a step above the limit"
    else:  # each target is one step at most from a bucket pose that was fed (a hold repeats one)
        fb = np.array(fed_buckets)
        for p in poses:
            assert np.any(np.all(np.abs(fb - p) <= AMAX + 1e-6, axis=1)), f"target {p} is a step above the limit"
        assert len(np.unique(np.round(poses, 6), axis=0)) > 3  # it did move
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
            pub_i.publish(msgs.camera_info_msg(D435_COLOR_640, stamp))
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
    # the controller starts it on receipt (stamp 0), in move_time, every joint within pi rad/s
    t = trajs[0].points[0].time_from_start
    assert (trajs[0].header.stamp.sec, trajs[0].header.stamp.nanosec) == (0, 0)
    assert (t.sec, t.nanosec) == (0, 100_000_000)
    # a pitch step whose wrist move is above pi rad/s in 0.1 s is slowed to the limit, not sent faster
    fast = [0.01, -0.015, 0.09, 0.35]
    q_fast = kin.inverse(fast, q0)
    assert np.abs(q_fast - q0).max() / 0.1 > math.pi
    pub_t.publish(msgs.pose4_msg(fast, probe.get_clock().now().to_msg()))
    assert wait_for(lambda: len(trajs) == 2)
    t = trajs[1].points[0].time_from_start.sec + trajs[1].points[0].time_from_start.nanosec * 1e-9
    speed = np.abs(np.array(trajs[1].points[0].positions) - q0) / t
    assert t > 0.1 and speed.max() <= math.pi + 1e-6 and bridge.stretched == 1
    for bad in ([3.0, 0.0, 0.1, 0.0], [math.nan, 0, 0.1, 0]):
        pub_t.publish(msgs.pose4_msg(bad, probe.get_clock().now().to_msg()))
    time.sleep(0.3)
    assert len(trajs) == 2 and bridge.refused == 2


@pytest.mark.parametrize("bad", ["builtin:nope", "/no/such/policy.npz"])
def test_policy_node_refuses_bad_policy(ros, bad):
    from prpd_policy_node.policy_node import PolicyNode

    from prpd_core.errors import PrpdError

    with pytest.raises(PrpdError):
        PolicyNode(context=ros.context, parameter_overrides=params(policy=bad))
