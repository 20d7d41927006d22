"""SimWorld: one MuJoCo model and state shared by the devices and skills of a scene.

Threading: ``lock`` (re-entrant) guards the model and data; every mj_step and
every scene copy for rendering takes it. Physics advances in control ticks
(``control_dt``, several mj_steps each) and only while something needs it:
a thread that waits on a motion steps the world itself (``run_until``), and a
background ticker steps it when a command was sent with ``wait=False`` and no
one else is driving. Faster than real time unless ``realtime_factor`` is set
(1.0: sim time follows wall time, for demos and for monitors that sample at a
wall-clock rate).
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Iterator, Literal, Optional, Union

from .render import RenderThread, ensure_gl_backend
from .scene import HomeScene, TabletopScene

if TYPE_CHECKING:
    import numpy as np

    from omniact_sdk.skills import CancelToken

    from .controllers import Controller
    from .oracle import GripperTruth, OracleState
    from .perturb import PerturbationInjector

__all__ = ["RunOutcome", "SimWorld"]

RunOutcome = Literal["done", "cancelled", "timeout"]


class SimWorld:
    """A simulated scene: what every scene shares (model, stepping, rendering,
    object poses). Each scene is a subclass owning its rig, its truth reader and
    its own perturbations (:class:`~omniact_sim_mujoco.tabletop.TabletopWorld`,
    :class:`~omniact_sim_mujoco.home.HomeWorld`); ``SimWorld(scene)`` builds the
    one for the scene it is given. Build with :meth:`tabletop` or :meth:`home`."""

    #: ``"tabletop"`` or ``"home"``.
    kind: ClassVar[str] = ""

    def __new__(cls, scene: Union[TabletopScene, HomeScene], **kwargs: Any) -> "SimWorld":
        if cls is SimWorld:  # the scene decides which world it is
            cls = _world_class(scene)
        return super().__new__(cls)

    def __init__(self, scene: Union[TabletopScene, HomeScene], *, realtime_factor: Optional[float] = None,
                 seed: int = 0, control_dt: float = 0.01) -> None:
        ensure_gl_backend()
        import mujoco

        self.scene = scene
        xml = self._model_xml()
        self.xml = xml
        self.model = mujoco.MjModel.from_xml_string(xml)
        self.data = mujoco.MjData(self.model)
        self.lock = threading.RLock()
        self.control_dt = control_dt
        self.substeps = max(1, round(control_dt / self.model.opt.timestep))
        if realtime_factor is not None and not realtime_factor > 0:
            raise ValueError(f"realtime_factor must be positive or None, got {realtime_factor}")
        self.realtime_factor = realtime_factor
        self.seed = seed
        self.controllers: list["Controller"] = []
        self._step_lock = threading.Lock()
        self._tick_cond = threading.Condition()
        self._drivers = 0  # threads driving the world synchronously (run_until)
        self._wake = threading.Event()
        self._ticker: Optional[threading.Thread] = None
        self._closed = False
        self._pace_anchor: Optional[tuple[float, float]] = None  # (wall, sim)
        self.render_thread = RenderThread(self.model, self.data, self.lock)
        self.camera_effects: dict[str, dict[str, Any]] = {}
        # Called as listener(phase, sim_time) when a skill enters a phase (not under the lock).
        self.phase_listeners: list[Callable[[str, float], None]] = []
        self.ticks = 0
        self.wall_in_ticks = 0.0

        from .perturb import PerturbationInjector

        self.perturbations: "PerturbationInjector" = PerturbationInjector(self, seed=seed)
        self.arm: Any = None
        self.gripper: Any = None
        self.base: Any = None
        self._attach_rig()
        mujoco.mj_forward(self.model, self.data)
        self.settle(0.3)

    # -- what each scene provides -------------------------------------------
    def _model_xml(self) -> str:
        """The MJCF of ``self.scene``."""
        raise NotImplementedError

    def _attach_rig(self) -> None:
        """Controllers and robot handles (``arm``/``gripper`` or ``base``)."""
        raise NotImplementedError

    def where(self, name: str) -> str:
        """Where an object is, in the scene's words (a container, a piece of furniture, ``floor``)."""
        raise NotImplementedError

    def gripper_truth(self) -> Optional["GripperTruth"]:
        return None

    def base_truth(self) -> Any:
        return None

    def parking_spot(self, index: int) -> tuple[float, float, float]:
        """Where the ``index``-th object taken out of the scene goes (out of every camera's view)."""
        raise NotImplementedError

    def displace_region(self, name: str, pos: Any) -> Optional[Callable[[float, float], bool]]:
        """Where a pushed-aside object may land (None: anywhere)."""
        return None

    # -- construction -----------------------------------------------------
    @classmethod
    def tabletop(cls, seed: Optional[int] = 0, layout: Optional[list[tuple[str, str, str]]] = None,
                 **kwargs: Any) -> "SimWorld":
        """The tabletop; ``layout`` lists ``(name, kind, container)`` instead of the default objects."""
        from .scene import tabletop_scene
        from .tabletop import TabletopWorld

        return TabletopWorld(tabletop_scene(seed, layout), seed=seed or 0, **kwargs)

    @classmethod
    def home(cls, seed: Optional[int] = 0, **kwargs: Any) -> "SimWorld":
        from .home import HomeWorld
        from .scene import home_scene

        return HomeWorld(home_scene(seed), seed=seed or 0, **kwargs)

    # -- time -------------------------------------------------------------
    @property
    def time(self) -> float:
        """Simulated seconds since the world was built."""
        return float(self.data.time)

    def busy(self) -> bool:
        return any(c.active for c in self.controllers)

    def tick(self) -> None:
        """One control period: controllers, scheduled perturbations, physics."""
        import mujoco

        start = time.perf_counter()
        with self.lock:
            t = self.data.time
            self.perturbations.update(t)
            for c in self.controllers:
                c.update(t)
            for _ in range(self.substeps):
                mujoco.mj_step(self.model, self.data)
            self.ticks += 1
        self.wall_in_ticks += time.perf_counter() - start
        with self._tick_cond:
            self._tick_cond.notify_all()
        self._pace()

    def _pace(self) -> None:
        if self.realtime_factor is None:
            return
        now = time.monotonic()
        sim = self.time
        if self._pace_anchor is None:
            self._pace_anchor = (now, sim)
            return
        w0, s0 = self._pace_anchor
        ahead = (sim - s0) / self.realtime_factor - (now - w0)
        if ahead > 0:
            time.sleep(ahead)
        elif ahead < -0.25:  # idle or fell behind: restart the clock instead of racing
            self._pace_anchor = (now, sim)

    def _try_tick(self) -> bool:
        if not self._step_lock.acquire(blocking=False):
            return False
        try:
            self.tick()
        finally:
            self._step_lock.release()
        return True

    @contextlib.contextmanager
    def driving(self) -> Iterator[None]:
        """Mark the calling thread as the one stepping the world (the background
        ticker stays out, so a skill's run is reproducible tick for tick)."""
        with self._tick_cond:
            self._drivers += 1
        try:
            yield
        finally:
            with self._tick_cond:
                self._drivers -= 1
            if self.busy():
                self.wake()

    def run_until(self, done: Callable[[], bool], *, cancel: Optional["CancelToken"] = None,
                  timeout: Optional[float] = None) -> RunOutcome:
        """Advance until ``done()`` (checked every tick), ``cancel`` is set, or
        ``timeout`` simulated seconds pass."""
        end = None if timeout is None else self.time + timeout
        with self.driving():
            while True:
                if done():
                    return "done"
                if cancel is not None and cancel.cancelled:
                    return "cancelled"
                if end is not None and self.time >= end:
                    return "timeout"
                if not self._try_tick():
                    with self._tick_cond:
                        self._tick_cond.wait(0.05)

    def run_for(self, seconds: float, *, cancel: Optional["CancelToken"] = None) -> RunOutcome:
        end = self.time + seconds
        out = self.run_until(lambda: self.time >= end - 1e-9, cancel=cancel)
        return "done" if out == "done" else out

    def settle(self, seconds: float = 0.3) -> None:
        self.run_for(seconds)

    def wake(self) -> None:
        """Ask the background ticker to step while any controller is active."""
        if self._closed:
            return
        if self._ticker is None or not self._ticker.is_alive():
            self._ticker = threading.Thread(target=self._ticker_loop, name="sim-ticker", daemon=True)
            self._ticker.start()
        self._wake.set()

    def _ticker_loop(self) -> None:
        while not self._closed:
            if self._drivers == 0 and self.busy():
                if not self._try_tick():
                    time.sleep(0.001)
                continue
            self._wake.wait(0.2)
            self._wake.clear()

    def wait_idle(self, timeout: float = 10.0) -> bool:
        """Block (wall clock) until no controller is active; steps if needed."""
        end = time.monotonic() + timeout
        while self.busy():
            if time.monotonic() > end:
                return False
            self.wake()
            with self._tick_cond:
                self._tick_cond.wait(0.02)
        return True

    # -- phases and perturbations ----------------------------------------------
    def phase(self, name: str, *, skill: str = "", item: str = "") -> None:
        """A skill announces the phase it enters; listeners see the scene before
        the perturbations bound to that phase fire."""
        for listener in list(self.phase_listeners):
            listener(name, self.time)
        with self.lock:
            self.perturbations.on_phase(name, skill=skill, item=item, t=self.time)

    # -- cameras ----------------------------------------------------------------
    def camera_names(self) -> list[str]:
        return [self.model.camera(i).name for i in range(self.model.ncam)]

    def render(self, camera: str, width: int = 320, height: int = 240) -> "np.ndarray":
        """An RGB frame of ``camera`` now, with its injected effects (noise)."""
        if camera not in self.camera_names():
            raise LookupError(f"no camera {camera!r} in the {self.kind} scene; cameras: {', '.join(self.camera_names())}")
        img = self.render_thread.render(camera, width, height)
        fx = self.camera_effects.get(camera) or self.camera_effects.get("*")
        if fx and fx.get("noise"):
            import numpy as np

            rng = fx["rng"]
            noisy = img.astype(np.int16) + rng.normal(0.0, fx["noise"], img.shape).astype(np.int16)
            img = np.clip(noisy, 0, 255).astype(np.uint8)
        return img

    def render_depth(self, camera: str, width: int = 320, height: int = 240) -> "np.ndarray":
        """A depth frame of ``camera`` now: metres along the optical axis (HxW float32), noise-free."""
        if camera not in self.camera_names():
            raise LookupError(f"no camera {camera!r} in the {self.kind} scene; cameras: {', '.join(self.camera_names())}")
        return self.render_thread.render(camera, width, height, depth=True).astype("float32", copy=False)

    def visible_objects(self, camera: str, width: int = 320, height: int = 240, min_pixels: int = 10) -> dict[str, int]:
        """Objects seen by ``camera`` and their pixel counts, from a segmentation
        render: occlusion and field of view decide, as for a real detector."""
        import numpy as np

        seg = self.render_thread.render(camera, width, height, segmentation=True)
        ids = seg[..., 0]
        types = seg[..., 1]
        import mujoco

        geom_ids = ids[(types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)]
        counts = np.bincount(geom_ids.ravel(), minlength=self.model.ngeom)
        out: dict[str, int] = {}
        for g in np.nonzero(counts)[0]:
            name = self.object_of_body(int(self.model.geom_bodyid[g]))
            if name:
                out[name] = out.get(name, 0) + int(counts[g])
        return {k: v for k, v in sorted(out.items()) if v >= min_pixels}

    # -- objects ----------------------------------------------------------------
    def object_names(self) -> list[str]:
        return [o.name for o in self.scene.objects]

    def object_of_body(self, body_id: int) -> Optional[str]:
        name = self.model.body(body_id).name
        return name[4:] if name.startswith("obj:") else None

    def object_pose(self, name: str) -> tuple["np.ndarray", "np.ndarray"]:
        """Position and rotation matrix of object ``name`` (true state)."""
        b = self.model.body(f"obj:{name}").id
        with self.lock:
            return self.data.xpos[b].copy(), self.data.xmat[b].reshape(3, 3).copy()

    def set_object_pose(self, name: str, pos: "np.ndarray | tuple[float, ...]", yaw: Optional[float] = None) -> None:
        """Teleport an object (perturbations, task set-up); velocities are zeroed."""
        import mujoco

        j = self.model.joint(f"obj:{name}")
        with self.lock:
            a, v = j.qposadr[0], j.dofadr[0]
            self.data.qpos[a:a + 3] = pos
            if yaw is not None:
                self.data.qpos[a + 3:a + 7] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
            self.data.qvel[v:v + 6] = 0.0
            mujoco.mj_forward(self.model, self.data)

    def oracle(self) -> "OracleState":
        """True world state, for evaluation only (benchmarks, tests); monitors and
        planners must never read it."""
        from .oracle import read_oracle

        with self.lock:
            return read_oracle(self)

    # -- teardown ---------------------------------------------------------------
    def close(self) -> None:
        self._closed = True
        self._wake.set()
        if self._ticker is not None and self._ticker is not threading.current_thread():
            self._ticker.join(timeout=2.0)
        self.render_thread.close()

    def __enter__(self) -> "SimWorld":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"<SimWorld {self.kind} seed={self.seed} t={self.time:.2f}s>"


def _world_class(scene: Union[TabletopScene, HomeScene]) -> type[SimWorld]:
    if isinstance(scene, TabletopScene):
        from .tabletop import TabletopWorld

        return TabletopWorld
    from .home import HomeWorld

    return HomeWorld
