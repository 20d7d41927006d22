"""The distribution as a plugin: its drivers and command are discovered, and
the CLI shows the command; a deployment names the drivers."""

from __future__ import annotations

from typing import Any

import pytest


def test_drivers_and_command_are_registered(make_plugin_host: Any) -> None:
    from omniact_sdk.plugins import resolve

    host = make_plugin_host("cameras")
    drivers = host.drivers()
    for name, cls in (("cameras.uvc", "UvcCamera"), ("cameras.stream", "StreamCamera"),
                      ("cameras.realsense", "RealSenseCamera")):
        assert resolve(drivers[name]).__name__ == cls
    assert host.commands()["calibrate"] == "omniact_cameras.commands.calibrate"


def test_cli_lists_calibrate(capsys: Any) -> None:
    from omniact_sdk.cli import main

    with pytest.raises(SystemExit):
        main(["calibrate", "--help"])
    text = capsys.readouterr().out
    assert "checkerboard or ChArUco" in text and "--board-to-base" in text


def test_configs_are_closed() -> None:
    from omniact_cameras.stream import StreamCameraConfig
    from omniact_cameras.uvc import UvcCameraConfig

    with pytest.raises(ValueError, match="extra"):
        UvcCameraConfig(devise=0)  # type: ignore[call-arg]
    with pytest.raises(ValueError, match="fourcc is four characters"):
        UvcCameraConfig(fourcc="MJPEG")
    with pytest.raises(ValueError, match="must start with rtsp://"):
        StreamCameraConfig(url="/dev/video0")


def test_password_is_not_printed() -> None:
    from omniact_cameras.stream import StreamCamera

    cam = StreamCamera({"url": "rtsp://admin:hunter2@127.0.0.1:9/live"}, name="gate")
    assert cam.describe_source() == "rtsp://admin:***@127.0.0.1:9/live"


def test_example_deployment_builds_without_connecting() -> None:
    """The example names all three drivers and a valid [settings.cameras]; building connects to nothing."""
    from pathlib import Path

    from omniact_cameras.scene import CamerasSettings
    from omniact_sdk.config import load_deployment
    from omniact_sdk.runtime import build_devices, plugin_host

    path = Path(__file__).resolve().parents[3] / "examples" / "deployments" / "ur5e_desk_cameras.toml"
    dep = load_deployment(str(path))
    devices = build_devices(dep, plugin_host(dep))
    assert {type(devices[n]).__name__ for n in ("front", "side", "wrist")} == {"UvcCamera", "StreamCamera",
                                                                              "RealSenseCamera"}
    assert all(d.state.value == "unconfigured" for d in devices.values())
    views = CamerasSettings.model_validate(dep.settings["cameras"]).views
    assert views["wrist"].role == "wrist" and views["front"].file == "front.yaml"
