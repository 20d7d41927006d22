"""The built-in planners and model clients, registered through the hook specs
like any plugin's (``intent``, ``llm``, ``hybrid``, ``scripted``, ``open_loop``; model
client ``openai``). Imports stay inside the factories so that loading the
plugin host stays cheap."""

from __future__ import annotations

from typing import Any, Callable

from ..plugins import hookimpl


def _intent(**options: Any) -> Any:
    from .intent import IntentPlanner

    return IntentPlanner(**options)


def _llm(**options: Any) -> Any:
    from .llm import make_llm_planner

    return make_llm_planner(**options)


def _hybrid(**options: Any) -> Any:
    from .hybrid import make_hybrid_planner

    return make_hybrid_planner(**options)


def _scripted(**options: Any) -> Any:
    from .scripted import ScriptedPlanner

    return ScriptedPlanner(**options)


def _open_loop(**options: Any) -> Any:
    from .scripted import OpenLoopPlanner

    inner = options.pop("inner", None)
    if isinstance(inner, dict):  # {"name": "intent", "options": {...}} from a deployment file
        factories = {"intent": _intent, "llm": _llm, "hybrid": _hybrid}
        inner = factories[inner.get("name", "intent")](**inner.get("options", {}))
    return OpenLoopPlanner(inner, **options)


def _openai(**options: Any) -> Any:
    from ..models.openai_chat import OpenAIChatClient

    return OpenAIChatClient(**options)


@hookimpl
def omniact_register_planners(register: Callable[[str, Callable[..., Any]], None]) -> None:
    register("intent", _intent)
    register("llm", _llm)
    register("hybrid", _hybrid)
    register("scripted", _scripted)
    register("open_loop", _open_loop)


@hookimpl
def omniact_register_model_clients(register: Callable[[str, Callable[..., Any]], None]) -> None:
    register("openai", _openai)
