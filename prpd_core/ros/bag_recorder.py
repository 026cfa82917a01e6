"""Trial bags: raw (CDR) messages from rclpy subscriptions written with ``rosbags`` (rosbag2 format
version 9, MCAP storage, zstd-compressed chunks of 1 MiB), one bag folder per trial, metadata in
``custom_data``. The metadata names the distro the messages come from (``jazzy``; rosbags writes its own
name there, which the recorder replaces in metadata.yaml and in the copy inside the mcap file).

``images`` picks what of the camera's image topics is kept (``IMAGE_PROFILES``): ``all`` (every frame),
``every:N`` (every N-th frame of each image topic) or ``none``; every other topic is kept whole.

A bag is always closed: ``BagRecorder`` is a context manager and ``close()`` is idempotent and also runs
at interpreter exit; a trial that did not reach its end is closed with ``prpd.partial = "true"`` and
``prpd.outcome`` saying why (interrupted, node crash, timeout), never dropped. Writes are locked so a
subscription thread and a closing thread cannot interleave.
"""

from __future__ import annotations

import atexit
import json
import re
import threading
import time
from collections.abc import Mapping
from pathlib import Path

from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from prpd_core.errors import PrpdError

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
META_PREFIX = "prpd."
ROS_DISTRO = "jazzy"
IMAGE_TYPE = "sensor_msgs/msg/Image"
IMAGE_PROFILES = ("all", "every:N", "none")
DEFAULT_BAG_IMAGES = "every:5"
"""Every 5th camera frame: a 12-trial hardware-chain evaluation stays under 100 MB (docs/ros.md, "Bags")."""
_DISTRO_LINE = re.compile(r"^(\s*ros_distro:) rosbags$", re.MULTILINE)


def image_stride(profile: str) -> int:
    """Frames per kept frame of an image topic for ``profile`` (0: none kept); PrpdError if malformed."""
    if profile == "all":
        return 1
    if profile == "none":
        return 0
    if profile.startswith("every:") and profile[6:].isdigit() and int(profile[6:]) >= 1:
        return int(profile[6:])
    raise PrpdError(f"image recording profile '{profile}' is not one of {', '.join(IMAGE_PROFILES)}")


def _with_distro(metadata: str) -> str:
    return _DISTRO_LINE.sub(rf"\1 {ROS_DISTRO}", metadata)


class BagRecorder:
    """One rosbag2 (mcap) being written; ``write(topic, msgtype, cdr_bytes, t_ns)``."""

    def __init__(self, path: str | Path, metadata: Mapping[str, object] | None = None, images: str = "all") -> None:
        self.path = Path(path)
        self.image_stride = image_stride(images)
        if self.path.exists():
            raise PrpdError(f"bag '{self.path}' already exists; choose another --bags folder")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)  # mcap chunk compression
        self._writer.open()
        storage = self._writer.storage  # the mcap file keeps a copy of metadata.yaml: name the real distro there
        close_storage = storage.close
        storage.close = lambda version, text: close_storage(version, _with_distro(text))
        self._seen: dict[str, int] = {}
        self._lock = threading.Lock()
        self._conns: dict[str, object] = {}
        self.counts: dict[str, int] = {}
        self.metadata: dict[str, str] = {}
        self.closed = False
        self.update_metadata(metadata or {})
        self.update_metadata({"partial": True, "outcome": "recording", "images": images})
        atexit.register(self.close)

    def update_metadata(self, values: Mapping[str, object]) -> None:
        for k, v in values.items():
            self.metadata[META_PREFIX + k] = v if isinstance(v, str) else json.dumps(v)

    def write(self, topic: str, msgtype: str, data: bytes, t_ns: int | None = None) -> None:
        """Append one serialized message; ``msgtype`` like ``geometry_msgs/msg/PoseStamped`` (images are
        thinned by the recording profile)."""
        with self._lock:
            if self.closed:
                return
            if msgtype == IMAGE_TYPE:
                seen = self._seen.get(topic, 0)
                self._seen[topic] = seen + 1
                if self.image_stride == 0 or seen % self.image_stride:
                    return
            conn = self._conns.get(topic)
            if conn is None:
                conn = self._writer.add_connection(topic, msgtype, typestore=TYPESTORE)
                self._conns[topic] = conn
            self._writer.write(conn, time.time_ns() if t_ns is None else t_ns, bytes(data))
            self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(
        self,
        outcome: str | None = None,
        partial: bool | None = None,
        extra: Mapping[str, object] | None = None,
    ) -> None:
        """Write the metadata and close the bag (safe to call more than once)."""
        with self._lock:
            if self.closed:
                return
            if outcome is not None:
                self.update_metadata({"outcome": outcome})
            if partial is not None:
                self.update_metadata({"partial": partial})
            self.update_metadata(dict(extra or {}))
            self.update_metadata({"message_counts": self.counts, "image_frames_seen": self._seen})
            for k, v in self.metadata.items():
                self._writer.set_custom_data(k, v)
            self._writer.close()
            meta = self.path / "metadata.yaml"
            meta.write_text(_with_distro(meta.read_text()))
            self.closed = True
        atexit.unregister(self.close)

    def __enter__(self) -> BagRecorder:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close()
        else:
            reason = (
                "interrupted" if issubclass(exc_type, KeyboardInterrupt) else f"error: {exc_type.__name__}"
            )
            self.close(outcome=reason, partial=True)


def read_bag(path: str | Path) -> dict:
    """Independent read-back: topics with counts and types, and the prpd metadata (decoded)."""
    import yaml
    from rosbags.rosbag2 import Reader

    path = Path(path)
    with Reader(path) as reader:
        topics = {c.topic: {"type": c.msgtype, "count": 0} for c in reader.connections}
        for conn, _, _ in reader.messages():
            topics[conn.topic]["count"] += 1
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    custom = meta.get("custom_data") or {}
    prpd = {}
    for k, v in custom.items():
        if k.startswith(META_PREFIX):
            try:
                prpd[k[len(META_PREFIX) :]] = json.loads(v)
            except (json.JSONDecodeError, TypeError):
                prpd[k[len(META_PREFIX) :]] = v
    return {"topics": topics, "metadata": prpd, "storage": meta.get("storage_identifier"),
            "ros_distro": meta.get("ros_distro")}
