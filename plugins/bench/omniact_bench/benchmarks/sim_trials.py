"""Adapter between the MuJoCo plugin and the monitor benchmark / tests.

- :func:`scene_calibration`: the static calibration of a tabletop world: the
  container footprints projected through each fixed camera's model (pose and
  field of view, as a camera calibration would give them), the wrist camera's
  gripper region, and each object class's nominal colour from the scene's
  catalogue. No live state is read: containers and cameras do not move.
- :func:`sim_rig`: a world with arm, gripper and cameras as HAL devices.

Imports the plugin lazily; nothing here runs at import time.
"""

from __future__ import annotations

import threading
from typing import TYPE_CHECKING, Any, Optional, Sequence

# The calibration lives with the simulator, which knows the camera models.
from omniact_sim_mujoco.calibration import WRIST_GRIPPER_REGION, project, scene_calibration

if TYPE_CHECKING:
    from omniact_sim_mujoco.world import SimWorld

__all__ = ["WRIST_GRIPPER_REGION", "condition_world", "frame_set", "open_loop_pick_and_place", "project",
           "run_live_trial", "run_offline_trial", "scene_calibration", "sim_rig"]

def sim_rig(world: "SimWorld", cameras: Sequence[str] = ("front", "side", "wrist"), width: int = 320,
            height: int = 240, depth: Sequence[str] = ()) -> dict[str, Any]:
    """Active HAL devices on ``world``: ``arm``, ``gripper``, one camera per name and,
    for each of ``depth``, its depth stream as a device ``<camera>_depth``. The
    frame pump reads cameras in this order, so the wrist's depth (what the watch
    decides from) comes last: the freshest frame when the check starts."""
    from omniact_sim_mujoco.drivers import SimArm, SimCamera, SimCameraConfig, SimGripper

    devices: dict[str, Any] = {"arm": SimArm(world=world, name="arm"), "gripper": SimGripper(world=world, name="gripper")}
    for cam in cameras:
        cfg = SimCameraConfig(camera=cam, width=width, height=height)
        devices[cam] = SimCamera(cfg, world=world, name=cam)
    for cam in sorted(depth, key=lambda c: c == "wrist"):
        cfg = SimCameraConfig(camera=cam, width=width, height=height, stream="depth")
        devices[f"{cam}_depth"] = SimCamera(cfg, world=world, name=f"{cam}_depth")
    for d in devices.values():
        d.configure()
        d.activate()
    return devices


def frame_set(images: dict[str, Any], sim_time: float) -> dict[str, Any]:
    """Frames by camera name; float images are depth (``32FC1``)."""
    import time as _time

    from omniact_sdk.hal.camera import Frame

    now = _time.monotonic()
    return {c: Frame(image=im, timestamp=now, camera=c, sim_time=sim_time,
                     encoding="32FC1" if im.dtype.kind == "f" else "rgb8") for c, im in images.items()}


def condition_world(world: "SimWorld", lighting: float, camera_noise: float) -> None:
    """Apply a trial's lighting scale and camera noise from the start on."""
    from omniact_sim_mujoco.perturb import Perturbation

    if abs(lighting - 1.0) > 1e-6:
        world.perturbations.schedule(Perturbation(kind="lighting_change", magnitude=lighting))
    if camera_noise > 0:
        world.perturbations.schedule(Perturbation(kind="camera_noise", magnitude=camera_noise))


def trial_perturbations(world: "SimWorld", trial: Any) -> list[Any]:
    """The trial's perturbation, its target named as the scene names it (a class such as "bowl"
    becomes the object the call would pick, "bowl_1")."""
    from omniact_sim_mujoco.expert import resolve_item
    from omniact_sim_mujoco.perturb import Perturbation

    if not trial.perturbation:
        return []
    spec = dict(trial.perturbation)
    if spec.get("target") and spec["target"] not in world.object_names():
        spec["target"] = resolve_item(world, spec["target"], trial.source) or spec["target"]
    return [Perturbation(**spec)]


def run_offline_trial(trial: Any, cameras: Sequence[str], width: int, height: int,
                      depth: Sequence[str] = ()) -> dict[str, Any]:
    """One trial as a captured episode: before / during / after frame sets, the
    skill's result, and the oracle's label (object ends in the target).
    ``depth`` lists fixed cameras whose depth streams are captured too (as
    devices ``<camera>_depth``, in the calibration with their geometry)."""
    from omniact_sim_mujoco.episodes import run_pick_episode
    from omniact_sim_mujoco.expert import resolve_item
    from omniact_sim_mujoco.world import SimWorld

    world = SimWorld.tabletop(trial.seed, layout=trial.layout())
    try:
        cal = scene_calibration(world, [c for c in cameras if c != "wrist"], [c for c in cameras if c == "wrist"],
                                width, height, depth=depth)
        obj = resolve_item(world, trial.item, trial.source) or trial.item
        condition_world(world, trial.lighting, trial.camera_noise)
        perts = trial_perturbations(world, trial)
        ep = run_pick_episode(world, trial.item, trial.source, trial.target, perturbations=perts, cameras=cameras,
                              size=(width, height), depth=depth)
        during = [frame_set(f.images, f.sim_time) for f in ep.frames if f.label in ("lift", "carry", "place")]
        return {"calibration": cal, "before": frame_set(ep.frames[0].images, ep.frames[0].sim_time), "during": during,
                "after": frame_set(ep.final.images, ep.final.sim_time), "result": ep.result,
                "label": ep.oracle.location(obj) == trial.target, "object": obj,
                "final_location": ep.oracle.location(obj)}
    finally:
        world.close()


def open_loop_pick_and_place() -> Any:
    """``pick_and_place`` as an open-loop policy: the scripted expert with its
    own grasp-loss check turned off, so it carries on after losing the object
    (the VLA behaviour the paper's monitor exists for). Preemption can then
    only come from the visual monitor."""
    from omniact_sdk.actions import ResultCode, SkillResult
    from omniact_sim_mujoco.drivers import SimArm, SimGripper
    from omniact_sim_mujoco.expert import PickAndPlaceRun, resolve_item
    from omniact_sim_mujoco.skills import PickAndPlace
    from omniact_sim_mujoco.tabletop import container_of

    class _OpenLoopRun(PickAndPlaceRun):
        def _lost(self) -> bool:
            return False

    class OpenLoopPickAndPlace(PickAndPlace):
        """pick_and_place without grasp sensing (open loop)."""

        def execute(self, params: Any, ctx: Any) -> Any:
            arms, grippers = ctx.devices_of(SimArm), ctx.devices_of(SimGripper)
            if not arms or not grippers:
                return SkillResult.failure(ResultCode.UNAVAILABLE, "needs a sim arm and gripper")
            arm, gripper = next(iter(arms.values())), next(iter(grippers.values()))
            if not (arm.is_active and gripper.is_active):
                return SkillResult.failure(ResultCode.UNAVAILABLE, "arm and gripper must be active")
            world = arm.world
            source = params.source
            if not source.strip():
                obj = resolve_item(world, params.item_name)
                source = container_of(world, obj) if obj else "table"
            return _OpenLoopRun(world, arm, gripper, params.item_name, source, params.target, cancel=ctx.cancel,
                                progress=ctx.progress, skill=self.name).run()

    return OpenLoopPickAndPlace()


class _GripTruth:
    """Samples the simulator's gripper truth every 20 ms of wall time while a live trial runs: whether the
    gripper held the trial's object, and the sim time it last let go of it (the world's lock keeps the reads
    off a half-stepped state)."""

    def __init__(self, world: Any, obj: str) -> None:
        self.world, self.obj = world, obj
        self.held_once = False
        self.released_at: Optional[float] = None
        self._holding = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="grip-truth", daemon=True)

    def start(self) -> "_GripTruth":
        self._thread.start()
        return self

    def _run(self) -> None:
        while not self._stop.wait(0.02):
            with self.world.lock:
                g, t = self.world.gripper_truth(), self.world.time
            holding = g is not None and g.holding == self.obj
            if self._holding and not holding:
                self.released_at = t
            self._holding = holding
            self.held_once = self.held_once or holding

    def lost_before(self, halted: Optional[float]) -> bool:
        """Held, then let go before ``halted`` (sim time): the halt did not cause it."""
        return halted is not None and self.released_at is not None and self.released_at <= halted

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(1.0)


#: Fingers this close with nothing between them closed on nothing (a grasp that missed).
_CLOSED_M = 0.005


def _failed_by_itself(truth: "_GripTruth", end: Any, obj: str, target: str, halted: Optional[float]) -> bool:
    """The oracle's word on a halt: the pick had already failed by itself. Either the object left the
    fingers before the halt (held, let go), or the fingers had closed on nothing; and it is neither in
    hand at the end nor in the target. Then halting the run was right."""
    if halted is None or end.gripper is None or end.gripper.holding == obj:
        return False
    if obj in end.objects and end.location(obj) == target:
        return False
    return truth.lost_before(halted) or end.gripper.width < _CLOSED_M


def run_live_trial(trial: Any, cameras: Sequence[str], width: int, height: int, rate_hz: float,
                   monitor_factory: Any, camera_devices: Any = None, depth: Sequence[str] = ()) -> dict[str, Any]:
    """One trial run live through the executor in real time (sim time follows
    wall time, so the monitor's wall-clock rate means what it says), with the
    open-loop skill. Returns the outcome and the preemption latency: the
    perturbation's onset (sim time) to the devices halted (sim time).
    ``camera_devices(world)``, if given, returns the active camera devices to
    watch through instead of the sim's own (e.g. drivers reading a stream of
    the world); they are shut down with the rest. ``depth`` lists cameras whose
    depth streams are devices too (``<camera>_depth``; the wrist's gives the
    watch its object-agnostic cues)."""
    from omniact_sim_mujoco.expert import resolve_item
    from omniact_sim_mujoco.oracle import read_oracle
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.engine import Executor, ExecutorSettings
    from omniact_sdk.skills import SkillRegistry

    world = SimWorld.tabletop(trial.seed, layout=trial.layout(), realtime_factor=1.0)
    devices = sim_rig(world, cameras if camera_devices is None else (), width, height, depth=depth)
    try:
        if camera_devices is not None:
            devices.update(camera_devices(world))
        cal = scene_calibration(world, [c for c in cameras if c != "wrist"], [c for c in cameras if c == "wrist"],
                                width, height, depth=[c for c in depth if c != "wrist"],
                                wrist_depth=[c for c in depth if c == "wrist"])
        condition_world(world, trial.lighting, trial.camera_noise)
        for pert in trial_perturbations(world, trial):
            world.perturbations.schedule(pert)
        reg = SkillRegistry()
        reg.register(open_loop_pick_and_place())
        step = reg.validate_step({"next_step": {"action": "pick_and_place", "parameters": {
            "item_name": trial.item, "source": trial.source, "target": trial.target}}})
        obj = resolve_item(world, trial.item, trial.source) or trial.item
        truth = _GripTruth(world, obj).start()
        try:
            with Executor(devices, monitor=monitor_factory(cal), clock=lambda: world.time,
                          config=ExecutorSettings(monitor_rate_hz=rate_hz, verify=False)) as ex:
                out = ex.execute(step).outcomes[0]
        finally:
            truth.stop()
        end = read_oracle(world)
        pre = out.result.data.get("preemption") or {}
        kinds = {"remove_object", "slip_after_lift", "displace_before_grasp"}
        onset = next((e.sim_time for e in end.perturbations if e.kind in kinds), None)
        halted = pre.get("halted_clock")
        latency = (halted - onset) * 1000 if (halted is not None and onset is not None and halted >= onset) else None
        # Where the time goes: onset -> the newest frame of the set that showed it (sampling, physics) ->
        # the check's verdict -> every device told to stop (wall clock, from that frame's capture).
        seen = (pre.get("anomaly") or {}).get("sim_time")
        frame_wall, detected_wall, halted_wall = pre.get("frame_wall"), pre.get("detected_wall"), pre.get("halted_wall")
        return {"code": out.result.code.value, "preempted": out.result.code.value == "PREEMPTED",
                "anomaly": (pre.get("anomaly") or {}).get("kind"), "onset_sim": onset, "halted_sim": halted,
                "anomaly_evidence": (pre.get("anomaly") or {}).get("evidence"),
                "frame_sim": seen, "onset_to_frame_ms": (seen - onset) * 1000 if seen is not None and onset is not None
                else None,
                "frame_to_verdict_ms": (detected_wall - frame_wall) * 1000 if frame_wall and detected_wall else None,
                "verdict_to_halt_ms": (halted_wall - detected_wall) * 1000 if detected_wall and halted_wall else None,
                "preemption_ms": latency, "checks": (out.result.data.get("monitor") or {}).get("checks"),
                "check_ms_median": (out.result.data.get("monitor") or {}).get("check_ms_median"),
                "held_once": truth.held_once, "released_sim": truth.released_at,
                # What physics takes before the fingers lose the object, and the halt after (negative: before).
                "onset_to_release_ms": (truth.released_at - onset) * 1000
                if truth.released_at is not None and onset is not None and truth.released_at >= onset else None,
                "release_to_halt_ms": (halted - truth.released_at) * 1000
                if halted is not None and truth.released_at is not None else None,
                "final_location": end.location(obj) if obj in end.objects else None,
                "gripper_width_at_end": end.gripper.width if end.gripper is not None else None,
                "lost_by_itself": _failed_by_itself(truth, end, obj, trial.target, halted)}
    finally:
        for d in devices.values():
            d.shutdown()
        world.close()
