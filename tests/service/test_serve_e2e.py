"""``omniact serve`` end to end, as a real process on a loopback port on the
embedded default (MuJoCo desk and home, the simulated home on a real Mosquitto):
the paper's six requests over HTTP with the event stream read, one request
cancelled mid-motion, the e-stop, the broker frozen (SIGSTOP) and restarted
(readiness flips and recovers), and SIGTERM (devices halted, memory intact, exit 0)."""

from __future__ import annotations

import os
import signal
import sqlite3
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="needs the serve extra: pip install 'omniact-sdk[serve]'")
pytest.importorskip("omniact_bench", reason="the embedded default ships with omniact-bench")
pytest.importorskip("mujoco", reason="the embedded default simulates with MuJoCo")
mosquitto = pytest.importorskip("omniact_iot_mqtt.mosquitto")

from ._client import EventReader, Served, deployment_file  # noqa: E402

pytestmark = [pytest.mark.mqtt, pytest.mark.sim, pytest.mark.slow]

# The six requests of `omniact demo` (omniact_bench.commands.demo.DEMO_RUNS), one per level and platform.
SIX = [
    "Pick up the pillbox from the tray and put it into the basket.",
    "Set the water heater's target temperature to 55°C.",
    "Check the simple steps for organizing the dishes, turn on the light to 80% brightness, put the bowls into "
    "the basket, and report the result.",
    "Go to the entrance area and check whether the umbrella is still there.",
    "Turn up the brightness of the living-room light, then go to the living room and check whether the remote "
    "control is on the sofa.",
    "Check whether it is going to rain today, turn on the entrance light, go to the entrance area and check whether "
    "the umbrella is still there, then report the result to me.",
]
MOVERS = ("arm", "gripper", "base")


def _wait_ready(served: Served, want: bool, timeout: float = 30.0) -> dict:
    deadline = time.monotonic() + timeout
    body: dict = {}
    while time.monotonic() < deadline:
        status, body = served.call("GET", "/readyz", timeout=10)
        if (status == 200) == want:
            return body
        time.sleep(0.3)
    raise AssertionError(f"readiness did not become {want} within {timeout} s: {body}")


@pytest.fixture
def broker():
    if mosquitto.mosquitto_binary() is None:
        pytest.skip("mosquitto is not installed")
    b = mosquitto.MosquittoBroker().start()
    yield b
    if b.proc is not None:
        os.kill(b.proc.pid, signal.SIGCONT)
    b.cleanup()


def test_serve_end_to_end(tmp_path: Path, broker) -> None:
    config = deployment_file(tmp_path, mqtt_url=broker.url)
    served = Served(config, tmp_path / "runs").start()
    try:
        events = EventReader(served)
        # -- the API is described and the deployment is ready ------------------------------
        status, openapi = served.call("GET", "/openapi.json")
        assert status == 200
        for path in ("/v1/requests", "/v1/requests/{request_id}", "/v1/estop", "/v1/estop/reset", "/v1/skills",
                     "/v1/devices", "/v1/memory", "/v1/events", "/livez", "/readyz"):
            assert path in openapi["paths"], path
        ready = _wait_ready(served, True)
        assert {c["name"] for c in ready["checks"]} >= {"devices", "iot_mqtt.client", "monitor"}
        status, skills = served.call("GET", "/v1/skills")
        assert status == 200 and "pick_and_place" in {s["name"] for s in skills["skills"]}
        status, bad = served.call("POST", "/v1/requests", {"text": ""})
        assert status == 422

        # -- the paper's six requests, one at a time through the queue ----------------------
        ids = []
        for text in SIX:
            status, body = served.call("POST", "/v1/requests", {"text": text})
            assert status == 202, body
            ids.append(body["id"])
        records = [served.wait_ended(i, timeout=240) for i in ids]
        for text, rec in zip(SIX, records):
            assert rec["text"] == text
            assert rec["status"] == "done", (text, rec["status"], rec["error"])
            assert rec["steps"] and rec["report"] == f"/v1/requests/{rec['id']}/report"
        starts = sorted((r["started"], r["finished"]) for r in records)
        assert all(a[1] <= b[0] for a, b in zip(starts, starts[1:])), "two requests ran at once"
        # The stream carried every request's calls, result codes, step records with verdicts and frame URLs.
        for rec in records:
            events.wait_for(lambda e, i=rec["id"]: e["kind"] == "ended" and e["request_id"] == i)
            kinds = {e["kind"] for e in events.events if e.get("request_id") == rec["id"]}
            assert {"queued", "started", "agent.call", "agent.result", "step", "ended"} <= kinds, kinds
        pick = next(o for s in records[0]["steps"] for o in s["outcomes"] if o["action"] == "pick_and_place")
        assert pick["code"] == "OK" and pick["verification"]["achieved"] is True and pick["verdict"]
        assert pick["frames"], pick
        status, png = served.call("GET", pick["frames"][0])
        assert status == 200 and png[:3] == b"\xff\xd8\xff"  # the executor writes frames as JPEG
        status, memory = served.call("GET", "/v1/memory")
        assert status == 200 and memory["stats"]["events"] > 0 and memory["last_request_context_tokens"] > 0

        # -- cancel one mid-motion: halted, reported CANCELLED, the devices usable again -------
        status, body = served.call("POST", "/v1/requests", {"text": SIX[3]})
        rid = body["id"]
        events.wait_for(lambda e: e["kind"] == "agent.call" and e["request_id"] == rid
                        and e["data"]["action"] in ("navigate_to", "go_to", "move_to"), timeout=60)
        status, body = served.call("DELETE", f"/v1/requests/{rid}")
        assert status == 200
        rec = served.wait_ended(rid)
        assert rec["status"] == "cancelled"
        codes = [o["code"] for s in rec["steps"] for o in s["outcomes"]]
        assert "CANCELLED" in codes, codes
        status, devices = served.call("GET", "/v1/devices")
        assert all(devices["devices"][d]["lifecycle"] == "active" for d in MOVERS), devices
        assert devices["estop"]["latched"] is False

        # -- e-stop: at once, latched, new requests refused, reset brings the devices back ----
        status, body = served.call("POST", "/v1/estop", {"reason": "test"})
        assert status == 200 and body["latched"] is True
        assert all(body["devices"][d]["lifecycle"] == "inactive" for d in MOVERS), body["devices"]
        status, body = served.call("POST", "/v1/requests", {"text": SIX[1]})
        assert status == 409 and "estop/reset" in body["detail"]
        assert any(c["name"] == "estop" and not c["ok"] for c in _wait_ready(served, False)["checks"])
        status, body = served.call("POST", "/v1/estop/reset")
        assert status == 200 and body["latched"] is False
        assert all(body["devices"][d]["lifecycle"] == "active" for d in MOVERS)
        _wait_ready(served, True)

        # -- the broker frozen (SIGSTOP): readiness sees it; thawed, it recovers ---------------
        assert broker.proc is not None
        os.kill(broker.proc.pid, signal.SIGSTOP)
        try:
            body = _wait_ready(served, False)
            failing = {c["name"]: c["detail"] for c in body["checks"] if not c["ok"]}
            assert "iot_mqtt.client" in failing and "round trip" in failing["iot_mqtt.client"], failing
            status, live = served.call("GET", "/livez")
            assert status == 200 and live["live"] is True  # alive, not ready
        finally:
            os.kill(broker.proc.pid, signal.SIGCONT)
        _wait_ready(served, True)
        # ... and restarted (killed, started again on the same port): the hub reconnects.
        broker.kill()
        _wait_ready(served, False)
        broker.start()
        _wait_ready(served, True, timeout=60)

        # -- SIGTERM in the middle of a request: halted, memory intact, exit 0 -------------------
        status, body = served.call("POST", "/v1/requests", {"text": SIX[0]})
        rid = body["id"]
        events.wait_for(lambda e: e["kind"] == "agent.call" and e["request_id"] == rid
                        and e["data"]["action"] == "pick_and_place", timeout=60)
        t0 = time.monotonic()
        assert served.proc is not None
        served.proc.send_signal(signal.SIGTERM)
        rc = served.proc.wait(60)
        took = time.monotonic() - t0
        events.close()
    finally:
        served.stop()
    stderr = served.stderr()
    assert rc == 0, stderr[-3000:]
    assert took < 30, took  # bounded: the shutdown timeout is 10 s
    stopped = "".join(served.stdout)
    assert "stopped; devices" in stopped
    assert all(f"'{d}': 'finalized'" in stopped for d in MOVERS), stopped
    assert '"cancelled_running": "' + rid + '"' in stderr
    # Memory: the SQLite file is whole and holds every request, the interrupted one included.
    with sqlite3.connect(tmp_path / "memory.db") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        text = " ".join(str(r) for r in db.execute("SELECT * FROM events").fetchall())
    for request in SIX:
        assert request in text
    run_json = next(p for p in (tmp_path / "runs").glob("*/run.json") if rid in p.read_text())
    assert '"outcome": "estop"' in run_json.read_text()
