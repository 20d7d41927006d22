"""``nav2.base``: a ROS 2 robot running Nav2 as a HAL ``MobileBase``.

Goals are ``nav2_msgs/action/NavigateToPose`` to the map-frame pose of a named
place (a TOML places table or inline ``locations``), sent over rosbridge v2.
Feedback (``current_pose``, ``distance_remaining``) becomes the state and the
skill's progress; ``cancel()`` cancels the goal; the result status and
``error_code`` become the state's status and fault (docs/nav2.md has the table).
``/amcl_pose`` gives the pose and whether the robot is localised,
``/battery_state`` the charge; ``max_speed`` goes to Nav2's ``/speed_limit``.

Each goal's callbacks are bound to that goal, so a late result of an earlier
goal can never be read as this one's; a success is taken only when the robot's
pose is within ``arrival_radius`` of the place."""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Optional

from pydantic import Field, model_validator

from omniact_sdk.hal import (
    BaseState,
    DeviceConfig,
    DeviceNotConnectedError,
    MobileBase,
    MobileBaseConfig,
    NavFault,
    NavStatus,
    Pose2D,
)

from . import messages as m
from .link import RosbridgeLink
from .places import load_places

log = logging.getLogger("omniact.nav2")

__all__ = ["Nav2Base", "Nav2Config"]


class Nav2Config(MobileBaseConfig):
    url: str = Field(default="ws://127.0.0.1:9090", description="rosbridge websocket, ws://host:port")
    transport: Literal["rosbridge"] = Field(default="rosbridge", description="rosbridge v2 (roslibpy); rclpy is "
                                                                            "an extension point")
    places_file: Optional[str] = Field(default=None, description="TOML table of map-frame poses; merged with "
                                                                 "locations")
    frame_id: str = Field(default="map", min_length=1)
    action: str = Field(default="/navigate_to_pose", pattern=r"^/")
    amcl_topic: str = Field(default="/amcl_pose", pattern=r"^/")
    battery_topic: Optional[str] = Field(default="/battery_state", pattern=r"^/")
    speed_limit_topic: Optional[str] = Field(default="/speed_limit", pattern=r"^/",
                                             description="nav2_msgs/SpeedLimit in m/s; None: max_speed is not sent")
    initial_place: Optional[str] = Field(default=None, description="publish /initialpose at this place on activate")
    min_battery: float = Field(default=0.15, ge=0, le=1, description="state of charge below which goals are refused")
    max_position_std: float = Field(default=0.5, gt=0, description="m; AMCL uncertainty above it is 'not localised'")
    arrival_radius: float = Field(default=0.35, gt=0, description="m from the place a success must end within")
    connect_timeout: float = Field(default=5.0, gt=0)
    feedback_timeout: float = Field(default=5.0, gt=0, description="s without any message from rosbridge during "
                                                                   "a goal before the link counts as lost")
    localization_wait: float = Field(default=2.0, ge=0, description="s configure waits for the first /amcl_pose")
    behavior_tree: str = Field(default="", description="'' = bt_navigator's default tree")

    @model_validator(mode="before")
    @classmethod
    def _places_from_file(cls, data: Any) -> Any:
        if not isinstance(data, dict) or not data.get("places_file"):
            return data
        table = load_places(data["places_file"])
        inline = dict(data.get("locations") or {})
        clash = sorted(set(inline) & set(table))
        if clash:
            raise ValueError(f"places named both in places_file and in locations: {', '.join(clash)}")
        out = dict(data, locations={**table, **inline})
        out.setdefault("frame_id", table.frame_id)
        return out

    @model_validator(mode="after")
    def _initial_place_known(self) -> "Nav2Config":
        if self.initial_place is not None and self.initial_place not in self.locations:
            raise ValueError(f"initial_place {self.initial_place!r} is not among the locations")
        return self


@dataclass
class _Goal:
    place: str
    pose: Pose2D
    id: Optional[str] = None  # roslibpy's goal id, set once sent
    status: NavStatus = NavStatus.MOVING
    fault: Optional[NavFault] = None
    message: str = ""
    distance_remaining: Optional[float] = None
    cancel_requested: bool = False
    heard: float = 0.0  # monotonic time of the last feedback (or the send)


class Nav2Base(MobileBase):
    kind: ClassVar[str] = "mobile_base"
    Config: ClassVar[type[DeviceConfig]] = Nav2Config
    config: Nav2Config

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._lock = threading.RLock()
        self._link: Optional[RosbridgeLink] = None
        self._action: Any = None
        self._topics: dict[str, Any] = {}
        self._goal: Optional[_Goal] = None
        self._pose = Pose2D(x=0.0, y=0.0, theta=0.0)
        self._pose_std: Optional[float] = None
        self._battery: Optional[float] = None
        self._charging = False
        self._stop_owed = False
        self._amcl_seen = threading.Event()
        self._heard = time.monotonic()  # last message of any kind from rosbridge
        self.stops_on_reconnect = 0  # how often the link came back with a goal to stop

    # -- lifecycle ---------------------------------------------------------------------
    def _on_configure(self) -> None:
        cfg = self.config
        link = RosbridgeLink(cfg.url, connect_timeout=cfg.connect_timeout, on_ready=self._reconnected,
                             on_close=self._link_lost)
        link.connect()
        self._link = link
        self._action = link.action(cfg.action, m.NAVIGATE_TO_POSE)
        amcl = link.topic(cfg.amcl_topic, m.POSE_COV_STAMPED)
        amcl.subscribe(self._on_amcl)
        self._topics["amcl"] = amcl
        if cfg.battery_topic:
            battery = link.topic(cfg.battery_topic, m.BATTERY_STATE)
            battery.subscribe(self._on_battery)
            self._topics["battery"] = battery
        if cfg.speed_limit_topic:
            self._topics["speed_limit"] = link.topic(cfg.speed_limit_topic, m.SPEED_LIMIT)
            self._topics["speed_limit"].advertise()
        if cfg.initial_place:
            self._topics["initialpose"] = link.topic("/initialpose", m.POSE_COV_STAMPED)
            self._topics["initialpose"].advertise()
        elif not self._amcl_seen.wait(cfg.localization_wait):  # AMCL latches its pose; a moment is enough
            log.warning("%s: no %s yet; goals are refused until the robot is localised", self.name, cfg.amcl_topic)

    def _on_activate(self) -> None:
        self._send_speed_limit()
        if self.config.initial_place:
            pose = self.config.locations[self.config.initial_place]
            self._topics["initialpose"].publish(self._link.message(m.pose_with_covariance(pose, self.config.frame_id)))

    def _on_cleanup(self) -> None:
        link, self._link = self._link, None
        for t in self._topics.values():
            try:
                t.unsubscribe() if t.is_subscribed else t.unadvertise()
            except Exception:  # noqa: BLE001 - the link may be gone already
                log.debug("%s: unsubscribe failed", self.name, exc_info=True)
        self._topics.clear()
        self._action = None
        self._amcl_seen.clear()
        if link is not None:
            link.close()

    def _on_shutdown(self) -> None:
        if self._link is not None:
            self._on_cleanup()

    def _send_speed_limit(self) -> None:
        topic = self._topics.get("speed_limit")
        if topic is not None:
            topic.publish(self._link.message({"header": m.header(self.config.frame_id), "percentage": False,
                                              "speed_limit": self.config.max_speed}))

    # -- topics (roslibpy's thread) ------------------------------------------------------
    def _on_amcl(self, msg: dict[str, Any]) -> None:
        self._heard_from_robot()
        pose = msg.get("pose") or {}
        with self._lock:
            self._pose = m.pose_from_msg(pose.get("pose") or {})
            self._pose_std = m.position_std(pose.get("covariance"))
        self._amcl_seen.set()

    def _on_battery(self, msg: dict[str, Any]) -> None:
        self._heard_from_robot()
        with self._lock:
            pct = msg.get("percentage")
            self._battery = None if pct is None or pct != pct else float(pct)  # NaN: unknown
            self._charging = msg.get("power_supply_status") == m.POWER_SUPPLY_CHARGING

    # -- goals ---------------------------------------------------------------------------------
    def _refusal(self) -> Optional[tuple[NavFault, str]]:
        if not self._localized():
            std = self._pose_std
            why = "no /amcl_pose received" if std is None else f"AMCL position uncertainty {std:.2f} m"
            return NavFault.LOCALIZATION_LOST, f"{why}; set the initial pose (initial_place or RViz)"
        if self._battery is not None and self._battery < self.config.min_battery and not self._charging:
            return NavFault.BATTERY_LOW, f"battery {self._battery:.0%} is below {self.config.min_battery:.0%}"
        return None

    def _localized(self) -> bool:
        return self._pose_std is not None and self._pose_std <= self.config.max_position_std

    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        link = self._link
        if link is None or not link.connected:
            raise DeviceNotConnectedError(f"{self.name}: rosbridge at {self.config.url} is not connected")
        goal = _Goal(place=name, pose=pose)
        with self._lock:
            refused = self._refusal()
            if refused is not None:
                goal.status, (goal.fault, goal.message) = NavStatus.FAILED, refused
                self._goal = goal
                return
            self._goal = goal
            self._heard = time.monotonic()
        args = {"pose": m.pose_stamped(pose, self.config.frame_id), "behavior_tree": self.config.behavior_tree}
        goal.id = self._action.send_goal(link.goal(args), lambda r: self._on_result(goal, r),
                                         lambda f: self._on_feedback(goal, f), lambda e: self._on_error(goal, e))

    def _on_feedback(self, goal: _Goal, fb: dict[str, Any]) -> None:
        self._heard_from_robot()
        with self._lock:
            if goal.status is not NavStatus.MOVING:
                return
            current = (fb.get("current_pose") or {}).get("pose")
            if current:
                self._pose = m.pose_from_msg(current)
            if fb.get("distance_remaining") is not None:
                goal.distance_remaining = float(fb["distance_remaining"])

    def _on_result(self, goal: _Goal, result: Any) -> None:
        self._heard_from_robot()
        status = getattr(result["status"], "value", result["status"])
        values = result.get("values") or {}
        values = values if isinstance(values, dict) else {"error_msg": str(values)}
        code, text = int(values.get("error_code") or 0), str(values.get("error_msg") or "")
        with self._lock:
            if goal.status is not NavStatus.MOVING:  # already ended (link lost)
                return
            if status == m.STATUS_SUCCEEDED and code == 0:
                off = self._pose.distance_to(goal.pose)
                if off <= self.config.arrival_radius:
                    goal.status, goal.message = NavStatus.ARRIVED, f"arrived at {goal.place}"
                    goal.distance_remaining = 0.0
                else:
                    goal.status, goal.fault = NavStatus.FAILED, NavFault.MISMATCH
                    goal.message = f"Nav2 reports success but the robot is {off:.2f} m from {goal.place}"
            elif status == m.STATUS_CANCELED:
                goal.status = NavStatus.CANCELLED
                if not goal.cancel_requested:
                    goal.fault, goal.message = NavFault.PREEMPTED, "the goal was cancelled by another client"
                else:
                    goal.message = f"cancelled on the way to {goal.place}"
            elif status == m.STATUS_ABORTED and code == 0 and not text and "error_code" in values:
                # Nav2's action server aborts, with no error, the goal a newer goal replaces
                goal.status, goal.fault = NavStatus.FAILED, NavFault.PREEMPTED
                goal.message = "Nav2 aborted the goal without an error: another goal preempted it"
            else:
                goal.status, goal.fault = NavStatus.FAILED, NavFault.ABORTED
                goal.message = f"Nav2 {_status_name(status)} the goal" + (f": error {code}" if code else "") \
                    + (f" {text}" if text else "")

    def _on_error(self, goal: _Goal, err: Any) -> None:
        text = str(err.get("values") if isinstance(err, dict) else err)
        with self._lock:
            if goal.status is not NavStatus.MOVING:
                return
            goal.status = NavStatus.FAILED
            goal.fault = NavFault.REJECTED if "reject" in text.lower() else NavFault.ABORTED
            goal.message = f"rosbridge: {text}"

    def _do_cancel(self) -> None:
        goal = self._goal
        if goal is None or goal.status is not NavStatus.MOVING:
            return
        goal.cancel_requested = True
        link = self._link
        if link is None or not link.connected or goal.id is None:
            with self._lock:
                self._stop_owed = True
            raise DeviceNotConnectedError(f"{self.name}: cannot cancel, rosbridge is not connected; the robot "
                                          "is stopped when the link is back")
        self._action.cancel_goal(goal.id)

    # -- the link --------------------------------------------------------------------------------
    def _link_lost(self, why: str = "") -> None:
        with self._lock:
            goal = self._goal
            if goal is not None and goal.status is NavStatus.MOVING:
                goal.status, goal.fault = NavStatus.FAILED, NavFault.LINK_LOST
                goal.message = why or f"lost rosbridge at {self.config.url} on the way to {goal.place}"
                self._stop_owed = True

    def _heard_from_robot(self) -> None:
        self._heard = time.monotonic()
        if self._stop_owed:  # a stalled link that flows again: stop what may still be driving
            self._reconnected()

    def _reconnected(self) -> None:
        """The link is back: a goal that was running when it dropped may still be
        driving, and rosbridge no longer knows its id, so cancel every goal."""
        with self._lock:
            owed, self._stop_owed = self._stop_owed, False
        if owed and self._link is not None and self._link.connected:
            srv = self._link.service(f"{self.config.action}/_action/cancel_goal", m.CANCEL_GOAL)
            srv.call(self._link.request(m.cancel_all_request()), callback=lambda _r: None,
                     errback=lambda e: log.warning("%s: cancel after reconnect failed: %s", self.name, e))
            self.stops_on_reconnect += 1
            log.warning("%s: rosbridge is back; cancelled the goal that was running when the link dropped", self.name)
        self._send_speed_limit()

    # -- status -------------------------------------------------------------------------------------
    def _do_status(self) -> BaseState:
        link = self._link
        if link is None or not link.connected:
            raise DeviceNotConnectedError(f"{self.name}: rosbridge at {self.config.url} is not connected")
        with self._lock:
            goal, pose = self._goal, self._pose
            silent = time.monotonic() - self._heard
            if goal is not None and goal.status is NavStatus.MOVING and silent > self.config.feedback_timeout:
                # A link that stalls without closing (robot powered off, Wi-Fi gone) reads like one that dropped.
                self._link_lost(f"no message from rosbridge at {self.config.url} for {silent:.1f} s on the way "
                                f"to {goal.place}")
            extra: dict[str, Any] = dict(pose=pose, location=self._place_at(pose), timestamp=time.monotonic(),
                                         battery=self._battery, localized=self._localized())
            if goal is None:
                return BaseState(status=NavStatus.IDLE, **extra)
            if goal.status is NavStatus.ARRIVED:
                extra["location"] = goal.place
            return BaseState(status=goal.status, fault=goal.fault, message=goal.message, target=goal.place,
                             goal_id=goal.id, distance_remaining=goal.distance_remaining, **extra)

    def _place_at(self, pose: Pose2D) -> Optional[str]:
        best = min(self.config.locations.items(), key=lambda kv: kv[1].distance_to(pose), default=None)
        if best is not None and best[1].distance_to(pose) <= self.config.arrival_radius:
            return best[0]
        return None


def _status_name(status: int) -> str:
    return {m.STATUS_ABORTED: "aborted", m.STATUS_CANCELED: "cancelled", m.STATUS_SUCCEEDED: "succeeded"}.get(
        status, f"ended (status {status})")
