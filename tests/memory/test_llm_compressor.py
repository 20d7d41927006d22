"""The LLM compressor against a real HTTP server on loopback that answers
like an OpenAI-compatible endpoint with canned completions."""

from __future__ import annotations

import json
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import pytest

from omniact_sdk.memory import HierarchicalMemory, OpenAICompatibleCompressor, PlannerStepEvent, UserRequest
from omniact_sdk.memory.records import Category, ReflectionKind


class _Endpoint:
    def __init__(self) -> None:
        self.requests: list[dict] = []
        self.answers: list[tuple[int, str]] = []  # (status, assistant content or raw body)
        endpoint = self

        class Handler(BaseHTTPRequestHandler):
            def do_POST(self) -> None:  # noqa: N802 - http.server API
                body = json.loads(self.rfile.read(int(self.headers["Content-Length"])))
                endpoint.requests.append({"path": self.path, "body": body,
                                          "auth": self.headers.get("Authorization")})
                status, content = endpoint.answers.pop(0) if endpoint.answers else (200, "{}")
                payload = (json.dumps({"choices": [{"message": {"role": "assistant", "content": content}}]})
                           if status == 200 else content)
                data = payload.encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args: object) -> None:
                pass

        self.server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.server.server_address[1]}/v1"

    def close(self) -> None:
        self.server.shutdown()
        self.server.server_close()


@pytest.fixture
def endpoint():
    ep = _Endpoint()
    yield ep
    ep.close()


EPISODE = {"topic": "drink order", "timestamp": "model time", "source_turn_range": "whatever",
           "task_request": "order a drink", "interaction_summary": "user asked; planner ordered tea",
           "actions_or_skills": ["web_search"], "outcome": "ordered", "important_observations": [],
           "open_questions": [], "evidence_snippets": ["I never take sugar"]}
LONG = {"topic": "diet", "hard_preferences": ["never sugar in drinks"], "soft_preferences": [],
        "current_needs": ["something warm this week"], "time_constraints": [], "forbidden_items": [],
        "decision_rules": [], "stable_user_preferences": [], "priority_order": [], "evidence_snippets": []}


def _segment(mem: HierarchicalMemory, t0: float) -> None:
    mem.record(UserRequest(text="Order me a tea. I never take sugar.", timestamp=t0))
    mem.record(PlannerStepEvent(reasoning="order it", actions=["web_search(query='tea')"], final=True,
                                timestamp=t0 + 5))


def test_summaries_and_rules_come_from_the_model_with_the_papers_prompts(endpoint, t0):
    endpoint.answers = [(200, "```json\n" + json.dumps(EPISODE) + "\n```"), (200, json.dumps(LONG))]
    comp = OpenAICompatibleCompressor(endpoint.url, "tiny", api_key="k")
    mem = HierarchicalMemory(compressor=comp)
    _segment(mem, t0)
    [s] = mem.summaries()
    assert s.summary["interaction_summary"] == "user asked; planner ordered tea"
    assert s.summary["source_turn_range"] == "events 1-2"  # bookkeeping is the store's, not the model's
    episodic, long_term = endpoint.requests
    assert episodic["path"] == "/v1/chat/completions" and episodic["auth"] == "Bearer k"
    assert episodic["body"]["response_format"] == {"type": "json_object"}
    system, user = (m["content"] for m in episodic["body"]["messages"])
    assert system.startswith("You are an episodic interaction log writer for an embodied planner.")
    assert "Level: Episodic" in user and "Source turn range: events 1-2" in user
    assert "user: Order me a tea. I never take sugar." in user
    lt_system, lt_user = (m["content"] for m in long_term["body"]["messages"])
    assert "hard_preferences" in lt_system and "Level: long_term" in lt_user
    prefs = {(r.category, r.content) for r in mem.reflections(ReflectionKind.PREFERENCE)}
    assert prefs == {(Category.HARD_PREFERENCE, "never sugar in drinks"),
                     (Category.CURRENT_NEED, "something warm this week")}
    assert comp.failures == 0


def test_endpoint_errors_fall_back_to_the_model_free_compressor(endpoint, t0):
    endpoint.answers = [(500, '{"error": "overloaded"}'), (200, "not json at all")]
    comp = OpenAICompatibleCompressor(endpoint.url, "tiny")
    mem = HierarchicalMemory(compressor=comp)
    _segment(mem, t0)
    [s] = mem.summaries()
    assert s.summary["evidence_snippets"] == ["I never take sugar."]
    assert comp.failures == 2
    # the fallback's own extraction kept the stated constraint
    assert [r.content for r in mem.reflections(ReflectionKind.PREFERENCE)] == ["I never take sugar."]


def test_unreachable_endpoint_falls_back_quickly(t0):
    comp = OpenAICompatibleCompressor("http://127.0.0.1:9/v1", "tiny", timeout_s=2)
    mem = HierarchicalMemory(compressor=comp)
    _segment(mem, t0)
    assert len(mem.summaries()) == 1 and comp.failures == 2
    with pytest.raises(ValueError, match="http"):
        OpenAICompatibleCompressor("127.0.0.1:8080", "m")
