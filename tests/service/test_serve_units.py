"""The pieces of ``omniact serve`` that need no running deployment: the bind
policy, run-folder retention, the event bus, ``[monitor] name = "none"``,
``omniact check`` and ``omniact drivers``, and the core importing without the extra."""

from __future__ import annotations

import asyncio
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from omniact_sdk.cli import main
from omniact_sdk.config import parse_deployment
from omniact_sdk.errors import ConfigError
from omniact_sdk.service.events import EventBus
from omniact_sdk.service.retention import prune_runs
from omniact_sdk.service.settings import ServeSettings, is_loopback


# -- bind policy ----------------------------------------------------------------------------
@pytest.mark.parametrize("host", ["127.0.0.1", "::1", "localhost", "127.0.0.2"])
def test_loopback_needs_no_token(host: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OMNIACT_SERVE_TOKEN", raising=False)
    assert is_loopback(host)
    ServeSettings(host=host).check_bind()


@pytest.mark.parametrize("host", ["0.0.0.0", "::", "192.168.1.5", "robot.local"])
def test_other_addresses_refused_without_a_token(host: str, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("OMNIACT_SERVE_TOKEN", raising=False)
    with pytest.raises(ConfigError, match="without a bearer token"):
        ServeSettings(host=host).check_bind()
    monkeypatch.setenv("OMNIACT_SERVE_TOKEN", "x" * 20)
    ServeSettings(host=host).check_bind()
    monkeypatch.setenv("OMNIACT_SERVE_TOKEN", "short")
    with pytest.raises(ConfigError, match="16 or more"):
        ServeSettings(host=host).check_bind()


def test_serve_refuses_a_public_bind_before_starting_anything(monkeypatch: pytest.MonkeyPatch,
                                                               capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.delenv("OMNIACT_SERVE_TOKEN", raising=False)
    t0 = time.monotonic()
    rc = main(["serve", "--host", "0.0.0.0", "--port", "0"])
    err = capsys.readouterr().err
    assert rc == 2 and "refusing to listen on '0.0.0.0' without a bearer token" in err
    assert time.monotonic() - t0 < 5  # refused up front: no deployment was started


# -- retention ---------------------------------------------------------------------------------
def _run(root: Path, name: str, age_s: float) -> Path:
    d = root / name
    (d / "frames").mkdir(parents=True)
    (d / "run.json").write_text("{}")
    t = time.time() - age_s
    os.utime(d / "run.json", (t, t))
    return d


def test_retention_keeps_the_newest_and_drops_the_old(tmp_path: Path) -> None:
    runs = [_run(tmp_path, f"r{i}", age_s=i * 10) for i in range(6)]
    old = _run(tmp_path, "ancient", age_s=90 * 86400)
    other = tmp_path / "not-a-run"
    other.mkdir()
    deleted = prune_runs(tmp_path, keep=3, max_age_s=30 * 86400, protect=[str(runs[4])])
    assert set(deleted) == {runs[3], runs[5], old}
    assert all(r.exists() for r in runs[:3]) and runs[4].exists() and other.exists()
    with pytest.raises(ValueError):
        prune_runs(tmp_path, keep=0, max_age_s=1)


# -- events ------------------------------------------------------------------------------------
def test_event_bus_replays_after_an_id_and_fans_out_across_threads() -> None:
    bus = EventBus(keep=10)
    first = bus.publish("a", n=1)
    bus.publish("b", n=2)

    async def go() -> list[dict]:
        sub, queue = bus.subscribe(after=first["seq"])
        await asyncio.to_thread(bus.publish, "c", n=3)  # from another thread
        got = [await asyncio.wait_for(queue.get(), 5) for _ in range(2)]
        bus.unsubscribe(sub)
        return got

    got = asyncio.run(go())
    assert [e["kind"] for e in got] == ["b", "c"]
    assert bus.subscribers == 0 and [e["n"] for e in bus.recent(after=0)] == [1, 2, 3]


# -- [monitor] name = "none" --------------------------------------------------------------------
def test_monitor_none_is_a_valid_deployment() -> None:
    from omniact_sdk.runtime import Runtime
    from omniact_sdk.session import Session

    dep = parse_deployment('[monitor]\nname = "none"\n')
    assert Runtime(dep).make_monitor() is None
    session = Session(dep)
    assert session.monitored is False


# -- omniact check / drivers ----------------------------------------------------------------------
def test_check_resolves_everything_without_starting(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    good = tmp_path / "good.toml"
    good.write_text('[monitor]\nname = "none"\n[memory]\nbackend = "memory"\n')
    assert main(["check", str(good), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ok"] is True and out["monitor"] == "none" and out["skills"] > 0

    bad = tmp_path / "bad.toml"
    bad.write_text('[devices.arm]\ndriver = "no_such.arm"\n[planner]\nname = "nope"\n'
                   '[monitor]\nname = "blind"\n[settings.serve]\nport = 99999\n')
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    for expected in ("devices.arm.driver: unknown driver 'no_such.arm'", "planner: unknown planner 'nope'",
                     "monitor.name: unknown monitor 'blind'", "settings.serve.port"):
        assert expected in out, out

    typo = tmp_path / "typo.toml"
    typo.write_text('[monitr]\nname = "none"\n')
    assert main(["check", str(typo)]) == 2
    assert "monitr: unknown key" in capsys.readouterr().err


def test_drivers_lists_the_registered_names(capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("omniact_sim_mujoco")
    assert main(["drivers", "--json"]) == 0
    rows = {r["driver"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["sim_mujoco.arm"]["class"].endswith("SimArm") and rows["sim_mujoco.arm"]["plugin"] != "?"


# -- the core without the extra -------------------------------------------------------------------
def test_core_and_cli_import_without_the_serve_extra(tmp_path: Path) -> None:
    """fastapi, uvicorn and prometheus_client are imported only when serving; a missing one names the extra."""
    code = ("import sys\n"
            "class Block:\n"
            "    def find_spec(self, name, *a):\n"
            "        if name.split('.')[0] in ('fastapi', 'uvicorn', 'prometheus_client', 'starlette'):\n"
            "            raise ImportError('blocked: ' + name)\n"
            "sys.meta_path.insert(0, Block())\n"
            "import omniact_sdk, omniact_sdk.cli, omniact_sdk.service.core\n"
            "from omniact_sdk.service.metrics import ServiceMetrics\n"
            "try:\n"
            "    ServiceMetrics()\n"
            "except Exception as e:\n"
            "    print(type(e).__name__, e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "MissingExtraError" in out.stdout and "serve" in out.stdout, out.stdout


# -- readiness: a device in error, a blind monitor, a resource probe ----------------------------------
def test_readiness_sees_a_device_in_error_a_blind_monitor_and_a_failing_probe() -> None:
    import threading
    from types import SimpleNamespace

    pytest.importorskip("numpy")
    from omniact_sdk.engine import Executor
    from omniact_sdk.service.health import readiness
    from omniact_sdk.testing.mock_hal import MockArm, MockCamera

    arm, cam = MockArm(name="arm"), MockCamera(name="cam")
    for dev in (arm, cam):
        dev.configure().activate()
    probe = SimpleNamespace(answer=None)
    probe.health = lambda timeout: probe.answer
    executor = Executor({"arm": arm, "cam": cam})
    session = SimpleNamespace(runtime=SimpleNamespace(devices={"arm": arm, "cam": cam}, resources={"hub": probe}),
                              executor=executor, monitored=True)

    def check() -> dict:
        result = readiness(session, timeout=0.5, idle=True, frames_lock=threading.Lock())  # type: ignore[arg-type]
        return {c.name: c for c in result.checks}

    assert all(c.ok for c in check().values()), check()
    cam.faults.fail("read", RuntimeError("lens cap on"), times=100)  # the monitor goes blind
    assert not check()["monitor"].ok and "lens cap on" in check()["monitor"].detail
    cam.faults.clear()
    arm.faults.fail("deactivate", RuntimeError("brake fault"))
    with pytest.raises(Exception):
        arm.deactivate()  # a failed transition puts the device in the error state
    assert not check()["devices"].ok and "arm: error" in check()["devices"].detail
    probe.answer = "broker did not answer a round trip within 0.5 s"
    assert not check()["hub"].ok and "round trip" in check()["hub"].detail
    probe.health = lambda timeout: time.sleep(5)  # a probe that hangs is itself the answer
    assert "no answer within" in check()["hub"].detail
    executor.estop.trigger("test")
    assert not check()["estop"].ok
    executor.close()
