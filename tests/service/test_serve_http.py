"""``omniact serve`` on a bare deployment (no simulator: quick), as a real
process: the bearer token, the admin token for deleting a reflection, the
metrics, a speech upload recognised by the offline ASR, and the queue."""

from __future__ import annotations

import http.client
import importlib.util
import json
import shutil
import uuid
from pathlib import Path
from urllib.parse import urlparse

import pytest

pytest.importorskip("fastapi", reason="needs the serve extra: pip install 'omniact-sdk[serve]'")

from omniact_sdk.service.client import ServiceClient  # noqa: E402

from ._client import Served  # noqa: E402

TOKEN, ADMIN = "t" * 24, "a" * 24
BARE = '[monitor]\nname = "none"\n[memory]\nbackend = "memory"\n[settings.web_tools]\nprovider = "offline"\n'


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory):
    folder = tmp_path_factory.mktemp("serve")
    config = folder / "bare.toml"
    config.write_text(BARE)
    s = Served(config, folder / "runs", env={"OMNIACT_SERVE_TOKEN": TOKEN, "OMNIACT_ADMIN_TOKEN": ADMIN},
               token=TOKEN).start()
    yield s
    assert s.stop() == 0


def _client(served: Served, token: str | None = TOKEN) -> ServiceClient:
    return ServiceClient(served.url, token=token)


def test_the_bearer_token_guards_the_api_but_not_health(served: Served) -> None:
    for method, path in (("GET", "/v1/skills"), ("POST", "/v1/estop"), ("GET", "/v1/devices")):
        assert _client(served, None).call(method, path)[0] == 401, path
        assert _client(served, "wrong" * 5).call(method, path)[0] == 401, path
    assert _client(served, None).call("GET", "/livez")[0] == 200
    status, ready = _client(served, None).call("GET", "/readyz")
    assert status == 200 and ready["ready"] is True, ready


def test_requests_wait_metrics_and_memory(served: Served) -> None:
    c = _client(served)
    status, body = c.call("POST", "/v1/requests?wait=120", {"text": "What time is it?"})
    assert status == 202 and body["status"] == "done", body
    assert body["final_report"], body
    status, metrics = c.call("GET", "/metrics")
    text = metrics.decode()
    assert 'omniact_request_outcomes_total{outcome="done"}' in text
    assert 'omniact_skill_results_total{code="OK",skill="current_time"}' in text
    assert "omniact_memory_context_tokens_count" in text
    status, mem = c.call("GET", "/v1/memory")
    assert status == 200 and mem["stats"]["events"] > 0 and mem["reflections"]
    status, body = c.call("GET", f"/v1/requests/{uuid.uuid4().hex[:12]}")
    assert status == 404


def test_deleting_a_reflection_needs_the_admin_token(served: Served) -> None:
    c = _client(served)
    reflection = c.call("GET", "/v1/memory")[1]["reflections"][0]
    path = f"/v1/memory/reflections/{reflection['id']}"
    assert c.call("DELETE", path)[0] == 403
    assert c.call("DELETE", path, headers={"X-Admin-Token": "b" * 24})[0] == 403
    status, body = c.call("DELETE", path, headers={"X-Admin-Token": ADMIN})
    assert status == 200 and body == {"deleted": reflection["id"]}
    assert reflection["id"] not in {r["id"] for r in c.call("GET", "/v1/memory")[1]["reflections"]}
    assert c.call("DELETE", path, headers={"X-Admin-Token": ADMIN})[0] == 404


@pytest.mark.skipif(shutil.which("espeak-ng") is None, reason="espeak-ng not installed (apt-get install espeak-ng)")
@pytest.mark.skipif(importlib.util.find_spec("pocketsphinx") is None, reason="needs the speech extra (pocketsphinx)")
def test_a_speech_upload_is_heard_and_run(served: Served, tmp_path: Path) -> None:
    from omniact_sdk.speech import EspeakTTS

    wav = EspeakTTS(rate=150).synthesize("What time is it?", tmp_path / "ask.wav").read_bytes()
    boundary = uuid.uuid4().hex
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"ask.wav\"\r\n"
            f"Content-Type: audio/wav\r\n\r\n").encode() + wav + f"\r\n--{boundary}--\r\n".encode()
    u = urlparse(served.url)
    conn = http.client.HTTPConnection(u.hostname, u.port, timeout=120)
    conn.request("POST", "/v1/requests/speech", body=body, headers={
        "Content-Type": f"multipart/form-data; boundary={boundary}", "Authorization": f"Bearer {TOKEN}"})
    resp = conn.getresponse()
    answer = json.loads(resp.read())
    conn.close()
    assert resp.status == 202, answer
    assert "time" in answer["heard"].lower(), answer
    rec = served.wait_ended(answer["id"])
    assert rec["source"] == "speech" and rec["status"] == "done", rec
