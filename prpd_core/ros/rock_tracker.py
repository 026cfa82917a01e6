"""The rock detector over time: keep the last good estimate while the rock is hidden, instead of jumping.

Each frame's detection is judged against the rock's recent good ones:
- ``ok``: found, with no more than ``occluded_inside`` of its silhouette hidden by something nearer the
  camera and surface normals that agree (``min_concentration``); it becomes the estimate;
- ``occluded``: found but under the tines (on 240 rendered scenes 0 % of the silhouette of every rock in
  view is covered, 4-23 % of the rocks under the tines from p5 to p95; a rock on the fork against its
  plate is not covered) or ragged: the last good estimate is kept;
- ``lost``: not found: the last good estimate is kept.
The previous estimate's pitch is the prior that picks the detector's 90° alias (prpd_core.ros.rock_detector).

A rock that is only partly in view (lifted on the fork towards the camera, out of the image) is not held:
its centroid moves with it, which is closer to the simulator's observation than a frozen pose. Holding
on a shrunken blob as well cost the trained Δ30 policy 5 of 8 paired hardware-chain episodes (2/8 against
8/8 without; bench/ros_equivalence.py --paired, paper DR).
"""

from __future__ import annotations

from dataclasses import dataclass

from prpd_core.ros.rock_detector import RockDetection

OK, OCCLUDED, LOST = "ok", "occluded", "lost"


@dataclass(frozen=True)
class RockEstimate:
    pose: tuple[float, float, float, float]
    """x, y, z, pitch in tray [m, rad]: this frame's detection when ``ok``, else the last good one."""
    state: str
    area_m2: float


class RockTracker:
    """``update(detection or None)`` once per frame -> the estimate to publish, or None before the first."""

    def __init__(self, occluded_inside: float = 0.02, min_concentration: float = 0.1) -> None:
        self.occluded_inside = occluded_inside
        self.min_concentration = min_concentration
        self.last: tuple[float, float, float, float] | None = None

    @property
    def prior(self) -> float:
        """The pitch whose alias the next detection should pick."""
        return 0.0 if self.last is None else self.last[3]

    def reset(self) -> None:
        self.last = None

    def update(self, det: RockDetection | None) -> RockEstimate | None:
        if det is None:
            return None if self.last is None else RockEstimate(self.last, LOST, 0.0)
        pose = (det.x, det.y, det.z, det.pitch)
        partial = det.occluded > self.occluded_inside or det.concentration < self.min_concentration
        if partial and self.last is not None:
            return RockEstimate(self.last, OCCLUDED, det.area_m2)
        self.last = pose
        return RockEstimate(pose, OCCLUDED if partial else OK, det.area_m2)
