"""rock_detector: colour image + aligned depth + camera_info -> /prpd/rock_pose (frame tray).

Colour and depth are paired by stamp (realsense stamps the aligned depth with the colour frame's time);
camera_info supplies the intrinsics; ``camera_in_tray`` (7 numbers) the extrinsics. The maths is in
prpd_core.ros.rock_detector. When the rock is not found (hidden by the bucket, out of view) the last
detection is re-published with the new image's stamp for up to ``hold_last_s`` seconds (node clock; < 0:
without limit), after which nothing is published and the policy node holds on the stale input."""

from __future__ import annotations

from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image

from prpd_core.errors import PrpdError
from prpd_core.ros import msgs
from prpd_core.ros.node_utils import declare, run
from prpd_core.ros.rock_detector import DEFAULT_CAMERA_IN_TRAY, RockDetector
from prpd_core.ros.topics import TOPICS


class RockDetectorNode(Node):
    def __init__(self, **node_kwargs) -> None:
        super().__init__("prpd_rock_detector", **node_kwargs)
        p = declare(
            self,
            {
                "hsv_low": ([100, 120, 50], "lower HSV bound of the rock colour (OpenCV: H 0-179)"),
                "hsv_high": ([130, 255, 255], "upper HSV bound (H below hsv_low's wraps through red)"),
                "camera_in_tray": (
                    list(DEFAULT_CAMERA_IN_TRAY),
                    "camera_color_optical_frame in tray [x y z qx qy qz qw]",
                ),
                "min_area_px": (30, "smallest blob accepted as the rock [pixels]"),
                "depth_scale": (0.001, "metres per depth unit (16UC1 mm)"),
                "max_pair_dt": (0.02, "colour and depth stamps further apart than this [s] are not paired"),
                "hold_last_s": (1.0, "re-publish the last detection for this long when the rock is not found [s]"),
            },
        )
        self.p = p
        self.detector = RockDetector(
            hsv_low=p["hsv_low"],
            hsv_high=p["hsv_high"],
            camera_in_tray=p["camera_in_tray"],
            min_area_px=int(p["min_area_px"]),
            depth_scale=float(p["depth_scale"]),
        )
        self.K = None
        self.color = None
        self.depth = None
        self.detections = 0
        self.misses = 0
        self.last: tuple[list[float], float] | None = None  # (pose4, time of its image)
        self.pub = self.create_publisher(PoseStamped, TOPICS["rock_pose"], 10)
        self.create_subscription(CameraInfo, TOPICS["color_info"], self.on_info, qos_profile_sensor_data)
        self.create_subscription(Image, TOPICS["color_image"], self.on_color, qos_profile_sensor_data)
        self.create_subscription(Image, TOPICS["depth_image"], self.on_depth, qos_profile_sensor_data)

    def on_info(self, msg: CameraInfo) -> None:
        try:
            self.K = msgs.intrinsics_from_msg(msg)
        except PrpdError as exc:
            self.get_logger().warn(str(exc), throttle_duration_sec=5.0)

    def on_color(self, msg: Image) -> None:
        self.color = msg
        self.try_detect()

    def on_depth(self, msg: Image) -> None:
        self.depth = msg
        self.try_detect()

    def try_detect(self) -> None:
        if self.color is None or self.depth is None or self.K is None:
            return
        tc, td = msgs.stamp_to_sec(self.color.header.stamp), msgs.stamp_to_sec(self.depth.header.stamp)
        if abs(tc - td) > self.p["max_pair_dt"]:
            return
        color, depth, self.color, self.depth = self.color, self.depth, None, None
        try:
            det = self.detector.detect(msgs.image_to_numpy(color), msgs.image_to_numpy(depth), self.K)
        except PrpdError as exc:
            self.get_logger().warn(str(exc), throttle_duration_sec=5.0)
            return
        t = msgs.stamp_to_sec(color.header.stamp)
        if det is None:
            self.misses += 1
            hold = float(self.p["hold_last_s"])
            if self.last is not None and (hold < 0 or t - self.last[1] <= hold):
                self.pub.publish(msgs.pose4_msg(self.last[0], color.header.stamp))
            else:
                self.get_logger().warn("no rock in view", throttle_duration_sec=2.0)
            return
        self.detections += 1
        pose = [det.x, det.y, det.z, det.pitch]
        self.last = (pose, t)
        self.pub.publish(msgs.pose4_msg(pose, color.header.stamp))


def main(args: list[str] | None = None) -> int:
    return run(RockDetectorNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
