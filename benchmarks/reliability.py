"""The figures of docs/reliability.md: what a slow, hostile or unlucky peer does
to a call, measured on loopback. Runs against whatever ``omniact_sdk`` is
imported, so the same script measures an older tree too:

    .venv/bin/python benchmarks/reliability.py                    # this tree
    PYTHONPATH=/path/to/old/tree:/path/to/old/tree/plugins/web_tools \\
        .venv/bin/python benchmarks/reliability.py --out old.json  # another one

Probes (each bounded; about 1.5 min in all against a tree without deadlines):
``late_action`` a cyber call reported TIMEOUT at 0.3 s whose skill POSTs at
1.0 s; ``starvation`` 10 calls that hang, then ``speak``; ``header_drip`` and
``body_drip`` a 1 s web-tool budget against a server dripping a byte every
0.1 s for 30 s; ``chat_drip`` the same against the chat client's 1 s timeout;
``chat_huge_body`` a 100 MB answer (peak RSS of a fresh process);
``planner_huge_answer`` a 2 MB planner answer: refused, and how much is kept.
Writes ``benchmarks/results/reliability.json``.
"""

from __future__ import annotations

import argparse
import inspect
import json
import resource
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any, Callable

DRIP_S = 30.0


def _server(handler: Callable[[socket.socket], None]) -> tuple[str, list[bytes], socket.socket]:
    sock = socket.create_server(("127.0.0.1", 0))
    seen: list[bytes] = []

    def one(conn: socket.socket) -> None:
        with conn:
            try:
                data = conn.recv(65536)
                if data:
                    seen.append(data)
                    handler(conn)
            except OSError:
                pass

    def serve() -> None:
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            threading.Thread(target=one, args=(conn,), daemon=True).start()

    threading.Thread(target=serve, daemon=True).start()
    return f"http://127.0.0.1:{sock.getsockname()[1]}", seen, sock


def _drip(head: bytes) -> Callable[[socket.socket], None]:
    def send(conn: socket.socket) -> None:
        conn.sendall(head)
        end = time.monotonic() + DRIP_S
        while time.monotonic() < end:
            conn.sendall(b"X")
            time.sleep(0.1)

    return send


def _ok(body: bytes) -> Callable[[socket.socket], None]:
    def send(conn: socket.socket) -> None:
        conn.sendall(b"HTTP/1.1 200 OK\r\nContent-Type: application/json\r\nContent-Length: %d\r\n"
                     b"Connection: close\r\n\r\n%s" % (len(body), body))

    return send


def _timed(fn: Callable[[], Any]) -> dict[str, Any]:
    t0 = time.monotonic()
    try:
        out: Any = fn()
        what = f"returned {type(out).__name__}"
    except Exception as exc:
        what = f"{type(exc).__name__}: {str(exc)[:100]}"
    return {"held_s": round(time.monotonic() - t0, 2), "result": what}


def late_action() -> dict[str, Any]:
    from omniact_sdk.actions import ActionType, Domain, SkillResult
    from omniact_sdk.engine import Executor, ExecutorSettings
    from omniact_sdk.skills import CancelToken, Skill, SkillRegistry
    from omniact_web_tools.safe_http import HttpPolicy, SafeHttpClient

    url, seen, sock = _server(_ok(b"{}"))
    t0 = time.monotonic()
    acted: list[float] = []

    class Late(Skill):
        """POSTs after its time limit, ignoring its token."""
        name, action_type, domain = "late", ActionType.TOOL, Domain.CYBER

        def execute(self, params: Any, ctx: Any) -> SkillResult:
            time.sleep(1.0)
            SafeHttpClient(HttpPolicy(retries=0), [url], cancel=CancelToken()).request("POST", url + "/door")
            acted.append(time.monotonic() - t0)
            return SkillResult.success()

    reg = SkillRegistry()
    reg.register(Late())
    with Executor(config=ExecutorSettings(call_timeout_s=0.3)) as ex:
        out = ex.execute(reg.validate_step({"next_step": {"action": "late", "parameters": {}}})).outcomes[0]
        reported = time.monotonic() - t0
        time.sleep(1.5)
    sock.close()
    return {"reported": out.result.code.value, "reported_at_s": round(reported, 2),
            "requests_after_report": len(seen), "acted_at_s": round(acted[0], 2) if acted else None}


def starvation() -> dict[str, Any]:
    from omniact_sdk.actions import ActionType, Domain, SkillResult
    from omniact_sdk.builtin import Speak
    from omniact_sdk.engine import Executor, ExecutorSettings
    from omniact_sdk.skills import Skill, SkillRegistry

    release = threading.Event()

    class Hang(Skill):
        """Blocks."""
        name, action_type, domain = "hang", ActionType.TOOL, Domain.CYBER

        def execute(self, params: Any, ctx: Any) -> SkillResult:
            release.wait(20)
            return SkillResult.success()

    reg = SkillRegistry()
    reg.register(Hang())
    reg.register(Speak())
    step = lambda a, p: reg.validate_step({"next_step": {"action": a, "parameters": p}})  # noqa: E731
    with Executor(config=ExecutorSettings(call_timeout_s=0.2)) as ex:
        hung = [ex.execute(step("hang", {})).outcomes[0].result.code.value for _ in range(10)]
        t0 = time.monotonic()
        said = ex.execute(step("speak", {"message": "hello"})).outcomes[0].result.code.value
        took = time.monotonic() - t0
    release.set()
    return {"hung": hung, "speak": said, "speak_s": round(took, 3)}


def web_drip(head: bytes) -> dict[str, Any]:
    from omniact_web_tools.safe_http import HttpPolicy, SafeHttpClient

    url, _, sock = _server(_drip(head))
    out = _timed(lambda: SafeHttpClient(HttpPolicy(timeout_s=1.0, retries=0), [url]).get(url + "/x"))
    sock.close()
    return {"budget_s": 1.0, **out}


def chat_drip() -> dict[str, Any]:
    from omniact_sdk.models.openai_chat import OpenAIChatClient, user_message

    url, _, sock = _server(_drip(b"HTTP/1.1 200 OK\r\n"))
    client = OpenAIChatClient(url + "/v1", timeout=1.0, max_retries=0, response_format="none")
    out = _timed(lambda: client.chat([user_message("hi")]))
    sock.close()
    return {"timeout_s": 1.0, **out}


def chat_huge_body() -> dict[str, Any]:
    """In a fresh process, so its peak RSS is this probe's."""
    proc = subprocess.run([sys.executable, __file__, "--probe", "huge"], capture_output=True, text=True, timeout=300)
    return json.loads(proc.stdout) if proc.returncode == 0 else {"error": proc.stderr[-300:]}


def _huge_in_process() -> dict[str, Any]:
    from omniact_sdk.models.openai_chat import OpenAIChatClient, user_message

    size = 100 * 1024 * 1024
    body = json.dumps({"choices": [{"message": {"content": "x" * size}}]}).encode()
    url, _, sock = _server(_ok(body))
    del body
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    client = OpenAIChatClient(url + "/v1", timeout=30, max_retries=0, response_format="none")
    out = _timed(lambda: client.chat([user_message("hi")]))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    sock.close()
    return {"body_mb": 100, "rss_growth_mb": round((peak - before) / 1024), **out}


def planner_huge_answer() -> dict[str, Any]:
    from omniact_sdk.builtin import Speak
    from omniact_sdk.models.openai_chat import OpenAIChatClient
    from omniact_sdk.planners.base import PlanningContext
    from omniact_sdk.planners.llm import LLMPlanner
    from omniact_sdk.skills import SkillRegistry

    answer = json.dumps({"current_step_analysis": {"task_progress": "y" * 2_000_000}, "next_step": None})
    url, _, sock = _server(_ok(json.dumps({"choices": [{"message": {"content": answer}}]}).encode()))
    reg = SkillRegistry()
    reg.register(Speak())
    planner = LLMPlanner(OpenAIChatClient(url + "/v1", max_retries=0, response_format="none"), max_repairs=0,
                         use_schema=False)
    out = _timed(lambda: planner.next_step(PlanningContext(request="hi", registry=reg)))
    sock.close()
    return {"answer_chars": len(answer), "kept_chars": sum(map(len, planner.last_answers)), **out}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "reliability.json"))
    parser.add_argument("--probe", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.probe == "huge":
        print(json.dumps(_huge_in_process()))
        return 0
    import omniact_sdk

    results: dict[str, Any] = {"tree": str(Path(omniact_sdk.__file__).parents[1]),
                               "chat_client_has_size_cap": "max_response_bytes" in inspect.signature(
                                   __import__("omniact_sdk.models.openai_chat", fromlist=["x"]).OpenAIChatClient
                               ).parameters}
    probes = {"late_action": late_action, "starvation": starvation,
              "header_drip": lambda: web_drip(b"HTTP/1.1 200 OK\r\n"),
              "body_drip": lambda: web_drip(b"HTTP/1.1 200 OK\r\nContent-Length: 100000\r\n\r\n"),
              "chat_drip": chat_drip, "chat_huge_body": chat_huge_body, "planner_huge_answer": planner_huge_answer}
    for name, probe in probes.items():
        results[name] = probe()
        print(f"{name:20s} {json.dumps(results[name])}", flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
