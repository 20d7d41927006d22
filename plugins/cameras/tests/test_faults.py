"""Camera faults on real links: a stream that dies (UNAVAILABLE, then
reconnect), a frozen stream (a camera fault, never "no change"), and
configure-time errors for a wrong resolution or a missing device. Then the
same faults under the executor while the simulated arm moves: the monitor
reports that it cannot see, which halts the call or refuses the next one."""

from __future__ import annotations

import threading
import time
from typing import Any, Callable, Iterator

import pytest

from omniact_sdk.hal import DeviceNotConnectedError

from .conftest import H, W, free_port

pytestmark = pytest.mark.sim

PICK = {"item_name": "pillbox", "source": "tray", "target": "basket"}


def _stream(url: str, **cfg: Any) -> Any:
    from omniact_cameras.stream import StreamCamera

    return StreamCamera({"url": url, "width": W, "height": H, "reconnect_initial_s": 0.1,
                         "reconnect_max_s": 0.5, **cfg}, name="front")


def _until(pred: Callable[[], bool], timeout: float = 15.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if pred():
            return True
        time.sleep(0.05)
    return pred()


@pytest.mark.parametrize("backend", ["pyav", "opencv"])
def test_stream_dies_is_unavailable_then_reconnects(make_mjpeg: Callable[..., Any], backend: str) -> None:
    srv = make_mjpeg(noise=2.0)
    cam = _stream(srv.url, backend=backend)
    with cam:
        cam.read()
        port = srv.port
        srv.close()  # the camera drops off the network
        assert _until(lambda: cam.status().state == "down")
        with pytest.raises(DeviceNotConnectedError, match="UNAVAILABLE"):
            cam.read()
        make_mjpeg(port=port, noise=2.0)  # it comes back at the same address
        assert _until(lambda: cam.status().state == "streaming")
        frame = cam.read()
        assert frame.image.shape == (H, W, 3)
        assert cam.status().reconnects >= 1


def test_frozen_stream_is_a_camera_fault(make_mjpeg: Callable[..., Any]) -> None:
    from omniact_cameras.capture import CameraFrozenError
    from omniact_sdk.hal import DeviceFaultError

    srv = make_mjpeg(noise=2.0)
    with _stream(srv.url, freeze_after_s=1.0) as cam:
        for _ in range(20):  # 1.3 s of live frames: a noisy image never repeats
            cam.read()
        srv.freeze()  # frames keep arriving, all the same JPEG
        assert _until(lambda: cam.status().state == "frozen", timeout=10)
        with pytest.raises(CameraFrozenError, match="frozen") as err:
            cam.read()
        assert isinstance(err.value, DeviceFaultError) and isinstance(err.value, ConnectionError)
        srv.freeze(False)
        assert _until(lambda: cam.status().state == "streaming", timeout=10)
        cam.read()


def test_wrong_resolution_is_a_configure_time_error(mjpeg: Any, video_file: Any) -> None:
    from omniact_cameras.capture import CameraModeError
    from omniact_cameras.uvc import UvcCamera

    cam = _stream(mjpeg.url, width=640, height=480)
    with pytest.raises(CameraModeError, match=r"configured 640x480, but .* gives 320x240; set width = 320"):
        cam.configure()
    assert cam.state.value == "unconfigured"
    uvc = UvcCamera({"device": str(video_file), "width": 1280, "height": 720}, name="front")
    with pytest.raises(CameraModeError, match="gives 320x240"):
        uvc.configure()


def test_missing_devices_are_configure_time_errors(tmp_path: Any) -> None:
    from omniact_cameras.realsense import RealSenseCamera
    from omniact_cameras.uvc import UvcCamera

    with pytest.raises(DeviceNotConnectedError, match="no video device or file '/dev/video97'"):
        UvcCamera({"device": "/dev/video97"}, name="front").configure()
    with pytest.raises(DeviceNotConnectedError, match="cannot open camera 7"):
        UvcCamera({"device": 7}, name="front").configure()
    with pytest.raises(DeviceNotConnectedError, match="no video device or file"):
        UvcCamera({"device": str(tmp_path / "nope.avi")}, name="front").configure()
    t0 = time.monotonic()
    with pytest.raises(DeviceNotConnectedError, match="cannot open http://127.0.0.1"):
        _stream(f"http://127.0.0.1:{free_port()}/stream.mjpg").configure()
    assert time.monotonic() - t0 < 5.0  # refused at once, not a hang
    pytest.importorskip("pyrealsense2")
    with pytest.raises(DeviceNotConnectedError, match="no RealSense camera found"):
        RealSenseCamera({}, name="rs").configure()


def test_bad_config_names_the_key() -> None:
    from omniact_sdk.config import parse_deployment
    from omniact_sdk.errors import ConfigError
    from omniact_sdk.runtime import Runtime

    dep = parse_deployment('[devices.front]\ndriver = "cameras.stream"\nconfig = { url = "ftp://cam/x" }\n')
    with pytest.raises(ConfigError, match=r"devices\.front\.config\.url: .*must start with rtsp://"):
        Runtime(dep).start()


def test_runtime_start_names_the_missing_camera() -> None:
    from omniact_sdk.config import parse_deployment
    from omniact_sdk.runtime import Runtime, StartupError

    dep = parse_deployment('[devices.front]\ndriver = "cameras.uvc"\nconfig = { device = "/dev/video98" }\n')
    with pytest.raises(StartupError, match=r"device 'front' \(UvcCamera\) failed to start: .*/dev/video98"):
        Runtime(dep).start()


# -- under the executor -------------------------------------------------------------


@pytest.fixture
def rig(world: Any, make_mjpeg: Callable[..., Any]) -> Iterator[dict[str, Any]]:
    """The simulated arm and gripper in real time, watched through an MJPEG stream of the front camera."""
    from omniact_sim_mujoco.calibration import scene_calibration
    from omniact_sim_mujoco.drivers import SimArm, SimGripper

    from omniact_sdk.physical import PickAndPlace
    from omniact_sdk.skills import SkillRegistry

    world.realtime_factor = 1.0
    srv = make_mjpeg(noise=2.0)
    cam = _stream(srv.url, freeze_after_s=1.0)
    devices = {"arm": SimArm(world=world, name="arm"), "gripper": SimGripper(world=world, name="gripper"),
               "front": cam}
    for d in devices.values():
        d.configure()
        d.activate()
    reg = SkillRegistry()
    reg.register(PickAndPlace())
    yield {"world": world, "server": srv, "devices": devices, "registry": reg,
           "calibration": scene_calibration(world, ["front"], [], W, H)}
    for d in devices.values():
        d.shutdown()


def _execute(rig: dict[str, Any], fault: Callable[[], None], **settings: Any) -> Any:
    from omniact_sdk.engine import Executor, ExecutorSettings
    from omniact_sdk.monitors.fast import FastMonitor

    arm = rig["devices"]["arm"]
    step = rig["registry"].validate_step({"next_step": {"action": "pick_and_place", "parameters": PICK}})

    def inject() -> None:  # once the arm is on its way
        if _until(lambda: arm.get_state().moving, timeout=20):
            time.sleep(0.5)
            fault()

    t = threading.Thread(target=inject, daemon=True)
    t.start()
    with Executor(rig["devices"], monitor=FastMonitor(rig["calibration"]), clock=lambda: rig["world"].time,
                  config=ExecutorSettings(verify=False, **settings)) as ex:
        first = ex.execute(step).outcomes[0]
        t.join(timeout=5)
        q0 = arm.get_state().joints
        second = ex.execute(step).outcomes[0]
    return first, second, q0, arm.get_state().joints


def test_stream_dies_mid_run_halts_then_refuses(rig: dict[str, Any]) -> None:
    first, second, q0, q1 = _execute(rig, rig["server"].close)
    assert first.result.code.value == "PREEMPTED", first.result
    assert "the monitor failed: no camera frames" in first.result.message
    assert first.result.data["last_progress"]["note"] != "done"  # halted on the way
    assert "UNAVAILABLE" in first.result.data["monitor_error"]
    assert not rig["devices"]["arm"].get_state().moving
    # The next physical call is refused before anything moves.
    assert second.result.code.value == "UNAVAILABLE", second.result
    assert "the monitor cannot see" in second.result.message and "UNAVAILABLE" in second.result.message
    assert max(abs(a - b) for a, b in zip(q0, q1)) < 1e-6


def test_stream_dies_with_refusal_off_starts_and_halts(rig: dict[str, Any]) -> None:
    first, second, q0, q1 = _execute(rig, rig["server"].close, refuse_unseen=False)
    assert first.result.code.value == "PREEMPTED"
    # Configured to start anyway: the frame timeout halts it instead.
    assert second.result.code.value == "PREEMPTED", second.result
    assert "no camera frames" in second.result.data["monitor_error"]


def test_frozen_stream_mid_run_halts_as_a_camera_fault(rig: dict[str, Any]) -> None:
    first, second, _, _ = _execute(rig, rig["server"].freeze)
    assert first.result.code.value == "PREEMPTED", first.result
    pre = first.result.data["preemption"]
    assert pre["anomaly"]["kind"] == "monitor_error"  # a camera fault, not a judgement about the scene
    assert "CameraFrozenError" in first.result.data["monitor_error"]
    assert second.result.code.value == "UNAVAILABLE"
    assert "frozen" in second.result.message
