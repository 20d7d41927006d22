"""``keenon.base``: the Keenon robot as a HAL ``MobileBase`` over bridge protocol v2.

The deployment names the places the planner may use (``locations``, with
``allowed_locations`` as the safety list); at configure time the driver checks
that the robot's own map knows every one of them at the configured pose, and
that the bridge can enforce ``max_speed``, so a typo or an unenforceable limit
is caught before the first ``navigate_to``, not in the middle of a task.

Every goal carries an id the driver makes; a state the bridge reports counts
for a goal only when it names that id and that place, so the previous goal's
"arrived" is never taken for this one."""

from __future__ import annotations

import logging
import threading
import time
import uuid
from dataclasses import dataclass
from typing import Any, ClassVar, Optional

from pydantic import Field

from omniact_sdk.errors import ConfigError
from omniact_sdk.hal import (
    BaseState,
    DeviceConfig,
    DeviceNotConnectedError,
    DeviceStateError,
    DeviceTimeoutError,
    MobileBase,
    MobileBaseConfig,
    NavFault,
    NavStatus,
    Pose2D,
)

from .bridge import PROTOCOL, BridgeClient, BridgeError, goal_path

log = logging.getLogger("omniact.keenon")

__all__ = ["KeenonBase", "KeenonConfig"]

#: Robot modes and refusal words of the protocol that are faults of the SDK.
_FAULTS = {"estop": NavFault.ESTOP, "localization_lost": NavFault.LOCALIZATION_LOST,
           "charging": NavFault.CHARGING, "battery_low": NavFault.BATTERY_LOW}
_GOAL_STATES = {"accepted": NavStatus.MOVING, "moving": NavStatus.MOVING, "arrived": NavStatus.ARRIVED,
                "cancelled": NavStatus.CANCELLED, "blocked": NavStatus.BLOCKED, "failed": NavStatus.FAILED}


class KeenonConfig(MobileBaseConfig):
    bridge_url: str = Field(description="the bridge's base URL, e.g. http://192.168.1.20:8090")
    timeout: float = Field(default=2.0, gt=0, description="per request, seconds")
    status_interval: float = Field(default=0.1, ge=0.02, le=5, description="s between status requests at most "
                                                                           "(one persistent connection)")
    accept_timeout: float = Field(default=3.0, gt=0, description="s the bridge may take to report a new goal")
    min_battery: float = Field(default=15.0, ge=0, le=100, description="percent; below it goals are refused")
    pose_tolerance: float = Field(default=0.25, gt=0, description="m a configured place may differ from the "
                                                                  "robot's map")
    arrival_radius: float = Field(default=0.35, gt=0, description="m from the place that counts as there")
    reconnect_interval: float = Field(default=0.5, gt=0, description="s between tries to reach a lost bridge")


@dataclass
class _Goal:
    id: str
    place: str
    pose: Pose2D
    sent: float
    fault: Optional[NavFault] = None  # refused before it started
    message: str = ""
    cancel_requested: bool = False


class KeenonBase(MobileBase):
    kind: ClassVar[str] = "mobile_base"
    Config: ClassVar[type[DeviceConfig]] = KeenonConfig
    config: KeenonConfig

    def __init__(self, config: Any = None, *, name: str = "") -> None:
        super().__init__(config, name=name)
        self._bridge = BridgeClient(self.config.bridge_url, self.config.timeout)
        self.robot_places: dict[str, Pose2D] = {}
        self._goal: Optional[_Goal] = None
        self._cached: Optional[tuple[float, dict[str, Any]]] = None
        self._stop_owed: Optional[str] = None  # a goal id to cancel as soon as the bridge answers again
        self._closing = threading.Event()
        self._watcher: Optional[threading.Thread] = None
        self._lock = threading.RLock()

    # -- lifecycle ---------------------------------------------------------------
    def _on_configure(self) -> None:
        info = self._bridge.get("/info")
        if not isinstance(info, dict) or info.get("protocol") != PROTOCOL:
            raise ConfigError(f"{self.name}: the bridge speaks protocol {info.get('protocol') if isinstance(info, dict) else '?'}"
                              f", this driver speaks {PROTOCOL}; update the bridge (docs/keenon.md)")
        self._check_speed(info.get("max_speed"))
        places = self._bridge.get("/places").get("places", {})
        self.robot_places = {n: Pose2D(**p) for n, p in places.items()}
        self._check_places()
        self._closing.clear()
        self._fetch(force=True)

    def _on_cleanup(self) -> None:
        self._closing.set()
        self._bridge.close()

    def _on_shutdown(self) -> None:
        self._closing.set()
        self._bridge.close()

    def _check_speed(self, limits: Any) -> None:
        want = self.config.max_speed
        if limits is None:
            raise ConfigError(f"{self.name}: the bridge cannot enforce a speed limit, so max_speed = {want} m/s "
                              "would be a promise nobody keeps; the bridge must report max_speed in /v2/info")
        lo, hi = float(limits["min"]), float(limits["max"])
        if not lo <= want <= hi:
            raise ConfigError(f"{self.name}: max_speed = {want} m/s is outside what the robot can enforce "
                              f"({lo}..{hi} m/s); set max_speed in that range")

    def _check_places(self) -> None:
        missing = sorted(set(self.config.locations) - set(self.robot_places))
        if missing:
            raise ConfigError(
                f"{self.name}: places not on the robot's map: {', '.join(missing)}; "
                f"the robot knows: {', '.join(sorted(self.robot_places)) or 'none'}"
            )
        tol = self.config.pose_tolerance
        moved = [f"{n} (configured ({p.x:.2f}, {p.y:.2f}), map ({m.x:.2f}, {m.y:.2f}))"
                 for n, p in self.config.locations.items()
                 for m in [self.robot_places[n]] if p.distance_to(m) > tol]
        if moved:
            raise ConfigError(f"{self.name}: places more than {tol} m from the robot's map: {'; '.join(moved)}; "
                              "fix the deployment's locations or the robot's map")

    # -- commands ------------------------------------------------------------------
    def _do_go_to(self, name: str, pose: Pose2D) -> None:
        self._pay_stop_owed()
        goal = _Goal(id=uuid.uuid4().hex, place=name, pose=pose, sent=time.monotonic())
        data = self._fetch(force=True)
        fault = self._refusal(data)
        if fault is not None:
            goal.fault, goal.message = fault
            self._set_goal(goal)
            return
        body = {"id": goal.id, "place": name, "max_speed": self.config.max_speed}
        status, answer = self._bridge.post("/goals", body)
        if status == 202 and isinstance(answer, dict) and answer.get("id") == goal.id:
            self._set_goal(goal)
            return
        err = BridgeError(status, answer)
        if err.reason in _FAULTS:
            goal.fault, goal.message = _FAULTS[err.reason], str(answer.get("message", err.reason))
            self._set_goal(goal)
            return
        if err.reason == "busy":
            raise DeviceStateError(f"{self.name}: the robot is busy ({answer})")
        if status == 202:
            raise DeviceNotConnectedError(f"{self.name}: the bridge accepted goal {answer} instead of {goal.id}")
        raise err

    def _refusal(self, data: dict[str, Any]) -> Optional[tuple[NavFault, str]]:
        """Why the robot must not start a goal now, read from its status."""
        mode = str(data.get("mode", "ready"))
        if mode in _FAULTS:
            return _FAULTS[mode], f"robot is in mode {mode}: {data.get('message', '')}".rstrip(": ")
        if data.get("localized") is False:
            return NavFault.LOCALIZATION_LOST, "robot is not localized; relocalize it on its map"
        battery = (data.get("battery") or {}).get("percent")
        if battery is not None and float(battery) < self.config.min_battery:
            return NavFault.BATTERY_LOW, f"battery {float(battery):.0f} % is below {self.config.min_battery:.0f} %"
        return None

    def _set_goal(self, goal: _Goal) -> None:
        with self._lock:
            self._goal = goal
            self._cached = None

    def _do_cancel(self) -> None:
        goal = self._goal
        if goal is None:
            return
        goal.cancel_requested = True
        self._cached = None
        try:
            self._bridge.post(goal_path(goal.id, "cancel"))
        except (DeviceNotConnectedError, DeviceTimeoutError):
            self._owe_stop(goal.id)
            raise

    # -- status --------------------------------------------------------------------
    def _fetch(self, force: bool = False) -> dict[str, Any]:
        """The bridge's status, at most once per ``status_interval``."""
        with self._lock:
            now = time.monotonic()
            if not force and self._cached is not None and now - self._cached[0] < self.config.status_interval:
                return self._cached[1]
            try:
                data = self._bridge.get("/status")
            except (DeviceNotConnectedError, DeviceTimeoutError):
                goal = self._goal
                if goal is not None and goal.fault is None and not goal.cancel_requested:
                    self._owe_stop(goal.id)  # it may still be driving: stop it when the bridge is back
                raise
            self._cached = (time.monotonic(), data)
            return data

    def _do_status(self) -> BaseState:
        data = self._fetch()
        self._pay_stop_owed()
        pose = Pose2D(**{k: float((data.get("pose") or {}).get(k, 0.0)) for k in ("x", "y", "theta")})
        battery = (data.get("battery") or {}).get("percent")
        extra = dict(pose=pose, location=data.get("location"), timestamp=time.monotonic(),
                     battery=None if battery is None else float(battery) / 100.0,
                     localized=data.get("localized"))
        goal = self._goal
        if goal is None:
            return BaseState(status=NavStatus.IDLE, message=str(data.get("message", "")), **extra)
        extra.update(target=goal.place, goal_id=goal.id)
        if goal.fault is not None:
            return BaseState(status=NavStatus.FAILED, fault=goal.fault, message=goal.message, **extra)
        reported = data.get("goal") or {}
        if reported.get("id") != goal.id:
            if time.monotonic() - goal.sent > self.config.accept_timeout:
                return BaseState(status=NavStatus.FAILED, fault=NavFault.MISMATCH, **extra,
                                 message=f"the bridge never reported goal {goal.id} (it reports "
                                         f"{reported.get('id')!r}); is it a protocol v2 bridge?")
            return BaseState(status=NavStatus.MOVING, message=f"goal to {goal.place} sent, not started yet", **extra)
        if reported.get("place") != goal.place:
            return BaseState(status=NavStatus.FAILED, fault=NavFault.MISMATCH, **extra,
                             message=f"goal {goal.id} is for {goal.place}, the bridge reports {reported.get('place')}")
        status = _GOAL_STATES.get(str(reported.get("state")), NavStatus.FAILED)
        message = str(reported.get("message", ""))
        mode = str(data.get("mode", "ready"))
        if status is NavStatus.MOVING and mode in _FAULTS:  # e.g. the e-stop button while driving
            return BaseState(status=NavStatus.FAILED, fault=_FAULTS[mode], message=f"robot mode {mode}", **extra)
        fault = _FAULTS.get(str(reported.get("fault"))) if reported.get("fault") else None
        if status is NavStatus.FAILED and fault is None:
            fault = NavFault.ABORTED
        if status is NavStatus.CANCELLED and not goal.cancel_requested:
            fault = NavFault.PREEMPTED  # cancelled on the robot's screen or by another client
        if status is NavStatus.ARRIVED:
            off = pose.distance_to(goal.pose)
            if off > self.config.arrival_radius:  # the pose decides, not the bridge's label
                return BaseState(status=NavStatus.FAILED, fault=NavFault.MISMATCH, **extra,
                                 message=f"bridge says arrived at {goal.place} but the robot is {off:.2f} m away")
            extra["location"] = goal.place
        return BaseState(status=status, fault=fault, message=message, **extra)

    # -- a link that died mid-goal ---------------------------------------------------
    def _owe_stop(self, goal_id: str) -> None:
        """Remember to cancel ``goal_id`` and keep trying in the background until
        the bridge answers: a robot that lost its supervisor must not drive on."""
        with self._lock:
            self._stop_owed = goal_id
            if self._watcher is not None and self._watcher.is_alive():
                return
            self._watcher = threading.Thread(target=self._watch, name=f"{self.name}-stop-on-reconnect", daemon=True)
            self._watcher.start()

    def _watch(self) -> None:
        while not self._closing.wait(self.config.reconnect_interval):
            try:
                if self._pay_stop_owed():
                    return
            except (DeviceNotConnectedError, DeviceTimeoutError, BridgeError):
                continue

    def _pay_stop_owed(self) -> bool:
        """Send the owed cancel; True when nothing is owed any more."""
        with self._lock:
            goal_id = self._stop_owed
            if goal_id is None:
                return True
            # /stop, not the goal's cancel: a restarted bridge no longer knows the goal id
            status, answer = self._bridge.post("/stop")
            if status != 200:
                raise BridgeError(status, answer)
            log.warning("%s: bridge is back; stopped the robot (goal %s was running when the link dropped)",
                        self.name, goal_id)
            self._stop_owed = None
            if self._goal is not None and self._goal.id == goal_id:
                self._goal.cancel_requested = True
            self._cached = None
            return True

