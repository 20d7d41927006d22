"""The HTTP API of ``omniact serve`` (FastAPI; the OpenAPI schema is at
``/openapi.json``, the interactive docs at ``/docs``). See docs/service.md."""

# No `from __future__ import annotations` here: FastAPI reads the endpoint annotations at run time.

import asyncio
import hmac
import json
import logging
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Optional

from pydantic import BaseModel, ConfigDict, Field

from ..errors import require

if TYPE_CHECKING:
    from .core import Service

__all__ = ["create_app"]

log = logging.getLogger("omniact.service.http")
access_log = logging.getLogger("omniact.service.access")
CONSOLE = Path(__file__).with_name("console")


class RequestIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    text: str = Field(min_length=1, max_length=4096, description="what to do, in words")


class EStopIn(BaseModel):
    model_config = ConfigDict(extra="forbid")
    reason: str = Field(default="emergency stop (API)", max_length=200)


def create_app(service: "Service") -> Any:
    require("fastapi", distribution="omniact-sdk", extra="serve")
    from fastapi import Depends, FastAPI, File, Header, HTTPException, Request, UploadFile
    from fastapi.responses import FileResponse, HTMLResponse, JSONResponse, Response, StreamingResponse
    from .. import __version__
    from .core import ServiceError

    token = service.settings.bearer_token()
    admin = service.settings.admin()

    app = FastAPI(title="OmniAct service", version=__version__,
                  description="One deployment kept up: requests (one physical request at a time, queued), "
                              "e-stop, skills, devices, memory, an SSE event stream, readiness and metrics.")

    def _matches(given: Optional[str], want: str) -> bool:
        return given is not None and hmac.compare_digest(given.encode(), f"Bearer {want}".encode())

    def authorised(authorization: Optional[str] = Header(default=None)) -> None:
        if token is not None and not _matches(authorization, token):
            raise HTTPException(401, "a bearer token is required (Authorization: Bearer ...)",
                                headers={"WWW-Authenticate": "Bearer"})

    def admin_only(x_admin_token: Optional[str] = Header(default=None)) -> None:
        if admin is None:
            raise HTTPException(403, "no admin token is configured ($OMNIACT_ADMIN_TOKEN or "
                                     "[settings.serve] admin_token)")
        if x_admin_token is None or not hmac.compare_digest(x_admin_token.encode(), admin.encode()):
            raise HTTPException(403, "the admin token is wrong or missing (X-Admin-Token)")

    @app.exception_handler(ServiceError)
    async def _service_error(request: Request, exc: ServiceError) -> JSONResponse:
        return JSONResponse({"detail": str(exc)}, status_code=exc.status)

    @app.middleware("http")
    async def _log(request: Request, call_next: Any) -> Any:  # JSON access log, one line per call
        t0 = time.monotonic()
        response = await call_next(request)
        if request.url.path not in ("/livez", "/metrics"):
            access_log.info(json.dumps({"method": request.method, "path": request.url.path,
                                        "status": response.status_code,
                                        "ms": round((time.monotonic() - t0) * 1000, 2)}))
        return response

    # -- health -------------------------------------------------------------------------
    @app.get("/livez", summary="liveness: the process answers")
    def livez() -> dict[str, Any]:
        return {"live": True, "uptime_s": round(time.time() - (service.started_at or time.time()), 3)}

    @app.get("/readyz", summary="readiness: broker, devices and monitor usable now (503 if not)")
    def readyz() -> JSONResponse:
        result = service.ready(cached_for=0.5)
        return JSONResponse(result.as_dict(), status_code=200 if result.ok else 503)

    @app.get("/metrics", summary="Prometheus metrics", response_class=Response)
    def metrics() -> Response:
        if service.metrics is None:
            raise HTTPException(404, "metrics are off")
        body, content_type = service.metrics.render()
        return Response(body, media_type=content_type)

    # -- requests ---------------------------------------------------------------------------
    api = [Depends(authorised)]

    @app.post("/v1/requests", status_code=202, dependencies=api,
              summary="queue a request (text); ?wait=S answers when it has ended (at most S seconds)")
    def post_request(body: RequestIn, wait: float = 0.0) -> dict[str, Any]:
        rec = service.submit(body.text)
        if wait > 0:
            rec.done.wait(min(wait, 600.0))
            return {**rec.summary(), "url": f"/v1/requests/{rec.id}"}
        return {"id": rec.id, "status": rec.status, "url": f"/v1/requests/{rec.id}"}

    @app.post("/v1/requests/speech", status_code=202, dependencies=api,
              summary="queue a request spoken in a WAV recording (offline ASR)")
    async def post_speech(audio: UploadFile = File(...)) -> dict[str, Any]:
        data = await audio.read(service.settings.max_upload_bytes + 1)
        if len(data) > service.settings.max_upload_bytes:
            raise HTTPException(413, f"the recording is larger than {service.settings.max_upload_bytes} bytes")
        text = await asyncio.to_thread(_transcribe, service, data)
        if not text.strip():
            raise HTTPException(422, "nothing was recognised in the recording")
        rec = service.submit(text, source="speech")
        return {"id": rec.id, "status": rec.status, "heard": text, "url": f"/v1/requests/{rec.id}"}

    @app.get("/v1/requests", dependencies=api, summary="the latest requests, newest first")
    def list_requests(limit: int = 50) -> dict[str, Any]:
        return {"requests": [r.summary() for r in service.records(max(1, min(limit, 1000)))],
                "queue": service.queue_length()}

    @app.get("/v1/requests/{request_id}", dependencies=api, summary="status, steps and report link")
    def get_request(request_id: str) -> dict[str, Any]:
        rec = service.get(request_id)
        if rec is None:
            raise HTTPException(404, f"no request {request_id!r}")
        return rec.as_json()

    @app.delete("/v1/requests/{request_id}", dependencies=api,
                summary="cancel: a waiting request never runs; the running one is halted")
    def cancel_request(request_id: str) -> dict[str, Any]:
        rec = service.cancel(request_id)
        if rec is None:
            raise HTTPException(404, f"no request {request_id!r}")
        return rec.summary()

    @app.get("/v1/requests/{request_id}/report", dependencies=api, response_class=HTMLResponse,
             summary="the run's self-contained HTML report")
    def report(request_id: str) -> Any:
        from ..report import write_report

        rec = service.get(request_id)
        if rec is None or not rec.run_dir:
            raise HTTPException(404, f"no run folder for request {request_id!r}")
        if not rec.ended:
            raise HTTPException(409, "the request is still running")
        return FileResponse(write_report(rec.run_dir), media_type="text/html")

    @app.get("/v1/requests/{request_id}/files/{path:path}", dependencies=api,
             summary="a file of the run folder (frames)")
    def run_file(request_id: str, path: str) -> Any:
        rec = service.get(request_id)
        if rec is None or not rec.run_dir:
            raise HTTPException(404, f"no run folder for request {request_id!r}")
        root = Path(rec.run_dir).resolve()
        target = (root / path).resolve()
        if root not in target.parents or not target.is_file():
            raise HTTPException(404, "no such file in the run folder")
        return FileResponse(target)

    # -- e-stop ---------------------------------------------------------------------------------
    @app.post("/v1/estop", dependencies=api, summary="emergency stop: halt every device now and latch")
    def estop(body: Optional[EStopIn] = None) -> dict[str, Any]:
        errors = service.estop((body or EStopIn()).reason)
        return {"latched": True, "device_errors": errors, "devices": service.device_states()}

    @app.post("/v1/estop/reset", dependencies=api, summary="clear the latch; devices re-activated")
    def estop_reset() -> dict[str, Any]:
        errors = service.reset_estop()
        return {"latched": service.estop_latched, "device_errors": errors, "devices": service.device_states()}

    # -- views ------------------------------------------------------------------------------------
    @app.get("/v1/skills", dependencies=api, summary="the action space with each skill's strict JSON schema")
    def skills() -> dict[str, Any]:
        return {"skills": service.skills()}

    @app.get("/v1/devices", dependencies=api, summary="HAL devices (lifecycle, last state) and IoT devices")
    def devices() -> dict[str, Any]:
        return {"deployment": service.deployment.name, "devices": service.device_states(),
                "iot": service.iot_devices(), "estop": {"latched": service.estop_latched}}

    @app.get("/v1/memory", dependencies=api, summary="memory context stats and reflections")
    def memory() -> dict[str, Any]:
        return service.memory_info()

    @app.delete("/v1/memory/reflections/{reflection_id}", dependencies=[*api, Depends(admin_only)],
                summary="deactivate a reflection (admin token: X-Admin-Token)")
    def delete_reflection(reflection_id: int) -> dict[str, Any]:
        if not service.delete_reflection(reflection_id):
            raise HTTPException(404, f"no active reflection {reflection_id}")
        return {"deleted": reflection_id}

    @app.get("/v1/events", dependencies=api, summary="server-sent events: every agent and service event")
    async def events(request: Request, last_event_id: Optional[str] = Header(default=None),
                     after: Optional[int] = None) -> StreamingResponse:
        start = after if after is not None else (int(last_event_id) if (last_event_id or "").isdigit() else None)
        sub, queue = service.bus.subscribe(start)

        async def stream() -> Any:
            try:
                yield ": omniact event stream\n\n"
                while True:
                    try:
                        event = await asyncio.wait_for(queue.get(), timeout=10.0)
                    except asyncio.TimeoutError:
                        if await request.is_disconnected():
                            return
                        yield ": keep-alive\n\n"
                        continue
                    yield f"id: {event['seq']}\nevent: {event['kind']}\ndata: {json.dumps(event, default=str)}\n\n"
            finally:
                service.bus.unsubscribe(sub)

        return StreamingResponse(stream(), media_type="text/event-stream",
                                 headers={"Cache-Control": "no-store", "X-Accel-Buffering": "no"})

    # -- console ----------------------------------------------------------------------------------------
    @app.get("/", include_in_schema=False)
    def index() -> Any:
        return FileResponse(CONSOLE / "index.html", media_type="text/html")

    @app.get("/console/{name}", include_in_schema=False)
    def console_file(name: str) -> Any:
        target = CONSOLE / name
        if "/" in name or not target.is_file():
            raise HTTPException(404, "no such console file")
        return FileResponse(target)

    return app


def _transcribe(service: "Service", data: bytes) -> str:
    from ..commands.run import transcribe

    runtime = service.session.runtime
    with tempfile.NamedTemporaryFile(suffix=".wav") as f:
        f.write(data)
        f.flush()
        return transcribe(f.name, runtime.registry, runtime.world_names())
