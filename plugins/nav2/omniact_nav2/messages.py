"""ROS 2 message shapes the driver and the loopback server exchange, as the
JSON dicts rosbridge uses, and the Nav2 / action_msgs codes.

Names and types: ``nav2_msgs/action/NavigateToPose`` (goal ``pose``
PoseStamped + ``behavior_tree``; feedback ``current_pose``, ``navigation_time``,
``estimated_time_remaining``, ``number_of_recoveries``, ``distance_remaining``;
result ``error_code`` + ``error_msg`` since Jazzy, empty before),
``action_msgs/msg/GoalStatus`` codes, ``geometry_msgs/PoseWithCovarianceStamped``
on ``/amcl_pose``, ``sensor_msgs/BatteryState`` on ``/battery_state``.
"""

from __future__ import annotations

import math
import time
from typing import Any, Mapping

from omniact_sdk.hal import Pose2D

NAVIGATE_TO_POSE = "nav2_msgs/action/NavigateToPose"
POSE_COV_STAMPED = "geometry_msgs/msg/PoseWithCovarianceStamped"
BATTERY_STATE = "sensor_msgs/msg/BatteryState"
SPEED_LIMIT = "nav2_msgs/msg/SpeedLimit"
CANCEL_GOAL = "action_msgs/srv/CancelGoal"
GOAL_STATUS_ARRAY = "action_msgs/msg/GoalStatusArray"

# action_msgs/msg/GoalStatus
STATUS_UNKNOWN, STATUS_ACCEPTED, STATUS_EXECUTING, STATUS_CANCELING = 0, 1, 2, 3
STATUS_SUCCEEDED, STATUS_CANCELED, STATUS_ABORTED = 4, 5, 6

# sensor_msgs/msg/BatteryState power_supply_status
POWER_SUPPLY_CHARGING = 1

__all__ = [
    "BATTERY_STATE", "CANCEL_GOAL", "GOAL_STATUS_ARRAY", "NAVIGATE_TO_POSE", "POSE_COV_STAMPED", "SPEED_LIMIT",
    "STATUS_ABORTED", "STATUS_ACCEPTED", "STATUS_CANCELED", "STATUS_CANCELING", "STATUS_EXECUTING",
    "STATUS_SUCCEEDED", "STATUS_UNKNOWN",
    "cancel_all_request", "header", "pose_from_msg", "pose_msg", "position_std", "pose_stamped",
    "pose_with_covariance", "yaw_of",
]


def header(frame_id: str, stamp: float | None = None) -> dict[str, Any]:
    t = time.time() if stamp is None else stamp
    return {"stamp": {"sec": int(t), "nanosec": int((t % 1) * 1e9)}, "frame_id": frame_id}


def pose_msg(pose: Pose2D) -> dict[str, Any]:
    """geometry_msgs/Pose of a planar pose (rotation about z)."""
    half = pose.theta / 2.0
    return {"position": {"x": pose.x, "y": pose.y, "z": 0.0},
            "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(half), "w": math.cos(half)}}


def pose_stamped(pose: Pose2D, frame_id: str) -> dict[str, Any]:
    return {"header": header(frame_id), "pose": pose_msg(pose)}


def pose_with_covariance(pose: Pose2D, frame_id: str, std_xy: float = 0.05, std_yaw: float = 0.05) -> dict[str, Any]:
    cov = [0.0] * 36
    cov[0] = cov[7] = std_xy ** 2
    cov[35] = std_yaw ** 2
    return {"header": header(frame_id), "pose": {"pose": pose_msg(pose), "covariance": cov}}


def yaw_of(q: Mapping[str, Any]) -> float:
    x, y, z, w = (float(q.get(k, 0.0)) for k in ("x", "y", "z", "w"))
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose_from_msg(msg: Mapping[str, Any]) -> Pose2D:
    """A planar pose from a geometry_msgs/Pose (or a PoseStamped's ``pose``)."""
    p = msg.get("position") or {}
    return Pose2D(x=float(p.get("x", 0.0)), y=float(p.get("y", 0.0)), theta=yaw_of(msg.get("orientation") or {}))


def position_std(covariance: Any) -> float:
    """The larger of the x and y standard deviations of a 6x6 row-major covariance."""
    try:
        return math.sqrt(max(float(covariance[0]), float(covariance[7]), 0.0))
    except (TypeError, IndexError, ValueError):
        return math.inf


def cancel_all_request() -> dict[str, Any]:
    """action_msgs/srv/CancelGoal request that cancels every goal of the action
    (zero goal id, zero stamp), so it works after a reconnect too."""
    return {"goal_info": {"goal_id": {"uuid": [0] * 16}, "stamp": {"sec": 0, "nanosec": 0}}}
