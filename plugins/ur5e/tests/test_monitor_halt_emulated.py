"""The visual monitor halts the UR5e through ur_rtde mid-move: the executor
watches the desk cameras while pick_and_place approaches the cup; the cup is
pushed aside in view; the fast (pixel) monitor flags it, the executor's halter
calls ``stop()`` on the arm, and the arm's stillness is read back over RTDE.

The cameras render a copy of the emulator's seeded scene in this process (the
emulator is another process); the push happens in that copy, which is what the
cameras see. The onset-to-stopped latency is printed; benchmarks/ursim.py keeps
the stop timings."""

from __future__ import annotations

import os
import threading
import time

import pytest

pytest.importorskip("rtde_receive")
pytest.importorskip("omniact_sim_mujoco")
os.environ.setdefault("MUJOCO_GL", "egl")
pytestmark = pytest.mark.sim


def test_fast_monitor_halts_the_arm_mid_approach(make_ursim, make_plugin_host, desk):
    import rtde_receive
    from omniact_sim_mujoco.calibration import scene_calibration
    from omniact_sim_mujoco.world import SimWorld

    from omniact_sdk.engine import Executor
    from omniact_sdk.monitors.fast import FastMonitor
    from omniact_sdk.physical import PickAndPlace, StrategyBook
    from omniact_sdk.physical.strategies import STRATEGY_BOOK
    from omniact_sdk.skills import SkillRegistry

    from omniact_ur5e.ursim.mujoco_world import desk_devices

    sim = make_ursim("--world", "tabletop", "--seed", str(desk.seed))
    world = SimWorld.tabletop(desk.seed)
    devices = desk_devices(sim, world, width=desk.width, height=desk.height, default_tcp_speed=0.1)
    watch = rtde_receive.RTDEReceiveInterface(sim.host)
    try:
        for dev in devices.values():
            dev.configure()
            dev.activate()
        reg = SkillRegistry()
        reg.register(PickAndPlace())
        step = reg.validate_step({"next_step": {"action": "pick_and_place",
                                                "parameters": {"item_name": "cup", "source": "table",
                                                               "target": "basket"}}})
        onset: dict[str, float] = {}

        def push_when_moving() -> None:
            end = time.monotonic() + 10
            while max(abs(v) for v in watch.getActualQd()) < 0.05 and time.monotonic() < end:
                time.sleep(0.005)
            time.sleep(0.2)  # well into the approach
            pos, _ = world.object_pose("cup")
            with world.lock:
                world.set_object_pose("cup", (pos[0] + 0.07, pos[1] + 0.07, pos[2] + 0.005))  # pushed aside
            onset["t"] = time.monotonic()
            while max(abs(v) for v in watch.getActualQd()) > 1e-3 and time.monotonic() < end:
                time.sleep(0.0005)
            onset["stopped"] = time.monotonic()

        pusher = threading.Thread(target=push_when_moving, daemon=True)
        pusher.start()
        monitor = FastMonitor(scene_calibration(world, fixed=("front", "side"), wrist=()))
        settings = {"skills": {"detector": "color", "detector_options": {"colors": desk.colors, "tolerance": 50},
                               "pick_and_place": "calibrated_grasp"},
                    "calibrated_grasp": desk.calibration(world)}
        with Executor(devices, monitor=monitor, settings=settings,
                      resources={STRATEGY_BOOK: StrategyBook.from_host(make_plugin_host())}) as ex:
            out = ex.execute(step).outcomes[0]
        pusher.join(15)
        assert out.result.code.value == "PREEMPTED", (out.result, sim.state()["log"])
        assert out.result.data["preemption"]["anomaly"]["kind"] == "object_displaced"
        state = sim.state()
        assert not state["moving"] and state["protective_stops"] == 0
        assert "stopped" in onset, "the arm never came to rest"
        # it stopped on the way: the TCP is still high above the table (the approach ends 0.14 m up)
        assert state["tcp_pose"][2] > 0.2 or abs(state["tcp_pose"][0] - (-0.28)) > 0.02
        print(f"onset -> stopped over RTDE: {(onset['stopped'] - onset['t']) * 1e3:.0f} ms; "
              f"detected {(out.result.data['preemption']['detected_wall'] - onset['t']) * 1e3:.0f} ms, "
              f"halted {(out.result.data['preemption']['halted_wall'] - onset['t']) * 1e3:.0f} ms after onset")
    finally:
        watch.disconnect()
        for dev in devices.values():
            dev.shutdown()
        world.close()
