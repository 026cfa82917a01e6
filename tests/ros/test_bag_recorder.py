"""Trial bags: written with rosbags (mcap, version 9), read back independently, partial trials kept."""

import signal
import subprocess
import sys
import textwrap

import pytest
import yaml
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore
from std_msgs.msg import String

from prpd_core.errors import PrpdError
from prpd_core.ros.bag_recorder import BagRecorder, read_bag


def test_write_and_read_back(tmp_path):
    path = tmp_path / "trial_000"
    with BagRecorder(path, {"policy_sha256": "ab" * 32, "trial_index": 0, "resolution_mm": 50.0}) as bag:
        for i in range(20):
            bag.write("/prpd/episode", "std_msgs/msg/String", serialize_message(String(data=f"{i}")), 1000 + i)
        bag.close(outcome="success", partial=False)
    bag.close()  # idempotent
    info = read_bag(path)
    assert info["storage"] == "mcap"
    assert info["topics"]["/prpd/episode"] == {"type": "std_msgs/msg/String", "count": 20}
    assert info["metadata"]["outcome"] == "success" and info["metadata"]["partial"] is False
    assert info["metadata"]["resolution_mm"] == 50.0
    # rosbags' own deserialiser and rclpy agree on the bytes
    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(path) as reader:
        raw = [(c, d) for c, _, d in reader.messages()]
    assert ts.deserialize_cdr(raw[3][1], raw[3][0].msgtype).data == "3"
    assert deserialize_message(raw[4][1], String).data == "4"
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9


def test_refuses_existing_bag(tmp_path):
    BagRecorder(tmp_path / "b").close()
    with pytest.raises(PrpdError, match="already exists"):
        BagRecorder(tmp_path / "b")


def test_exception_marks_partial(tmp_path):
    with pytest.raises(KeyboardInterrupt), BagRecorder(tmp_path / "b") as bag:
        bag.write("/x", "std_msgs/msg/String", serialize_message(String(data="x")))
        raise KeyboardInterrupt
    info = read_bag(tmp_path / "b")
    assert info["metadata"]["partial"] is True and info["metadata"]["outcome"] == "interrupted"


def test_sigterm_in_another_process_still_closes_the_bag(tmp_path):
    script = textwrap.dedent(f"""
        import signal, sys, time
        from rclpy.serialization import serialize_message
        from std_msgs.msg import String
        from prpd_core.ros.bag_recorder import BagRecorder
        signal.signal(signal.SIGTERM, lambda *a: sys.exit(143))  # what the runner does: unwind, then atexit
        bag = BagRecorder({str(tmp_path / "b")!r}, {{"trial_index": 7}})
        bag.write("/x", "std_msgs/msg/String", serialize_message(String(data="x")))
        print("ready", flush=True)
        time.sleep(30)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "ready"
    proc.send_signal(signal.SIGTERM)
    proc.wait(timeout=20)
    info = read_bag(tmp_path / "b")
    assert info["topics"]["/x"]["count"] == 1
    assert info["metadata"]["partial"] is True and info["metadata"]["trial_index"] == 7


def _image_bytes(i: int) -> bytes:
    from sensor_msgs.msg import Image

    img = Image(height=48, width=64, encoding="rgb8", step=64 * 3)
    img.data = bytes([i % 7]) * (48 * 64 * 3)  # compressible, as camera frames of a still scene are
    return serialize_message(img)


@pytest.mark.parametrize(("profile", "kept"), [("all", 30), ("every:10", 3), ("none", 0)])
def test_zstd_chunks_jazzy_distro_and_image_profiles_read_by_the_mcap_library(tmp_path, profile, kept):
    """Chunks are zstd-compressed, the metadata names jazzy, images follow the profile, the other topics are
    whole; the Foxglove mcap reader (independent of rosbags) opens the file."""
    from mcap.reader import make_reader

    path = tmp_path / "trial_000"
    with BagRecorder(path, images=profile) as bag:
        for i in range(30):
            bag.write("/camera/camera/color/image_raw", "sensor_msgs/msg/Image", _image_bytes(i), 1000 + i)
            bag.write("/prpd/episode", "std_msgs/msg/String", serialize_message(String(data=f"{i}")), 1000 + i)
    info = read_bag(path)
    assert info["ros_distro"] == "jazzy"
    assert info["topics"]["/prpd/episode"]["count"] == 30
    assert info["topics"].get("/camera/camera/color/image_raw", {"count": 0})["count"] == kept
    assert info["metadata"]["images"] == profile
    mcap_file = next(path.glob("*.mcap"))
    with mcap_file.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert {c.compression for c in summary.chunk_indexes} == {"zstd"}
        counts = {}
        for _, channel, _ in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
        stored = next(m for m in reader.iter_metadata() if m.name == "rosbag2")
    assert counts.get("/prpd/episode") == 30
    assert "ros_distro: jazzy" in stored.metadata["serialized_metadata"]
    if kept:
        raw = sum(len(_image_bytes(i)) for i in range(0, 30, 30 // kept))
        assert mcap_file.stat().st_size < raw / 5  # compressed (schemas and index included)


def test_bad_image_profile_is_refused(tmp_path):
    with pytest.raises(PrpdError, match="every:N"):
        BagRecorder(tmp_path / "b", images="every:0")
