"""The LLM/VLM planner: one structured next step per round from a chat model
over an OpenAI-compatible endpoint, validated against the skill registry, with
a bounded repair loop when the model's answer does not validate."""

from __future__ import annotations

import inspect
import json
import re
import time
from typing import TYPE_CHECKING, Any, Optional, Protocol, Sequence

from ..actions import PlannerStep
from ..validation import MAX_RAW_CHARS, StepIssue, StepValidationError
from . import prompts
from .errors import PlannerError

if TYPE_CHECKING:
    from ..models.openai_chat import ChatCompletion, Message
    from .base import PlanningContext


class ChatModel(Protocol):
    """What the planner needs from a model client (``OpenAIChatClient`` has it)."""

    def chat(self, messages: Sequence["Message"], *, schema: Optional[dict[str, Any]] = None,
             schema_name: str = "answer") -> "ChatCompletion": ...


_FENCE = re.compile(r"^```(?:json)?\s*|\s*```$", re.IGNORECASE)


def extract_json(text: str) -> Any:
    """The JSON object in a model answer, tolerating code fences and prose around it,
    and raw control characters inside strings: llama-cpp-python's JSON grammar
    lets a constrained model write a raw newline into a string."""
    if len(text) > MAX_RAW_CHARS:  # refused unread: neither parsed nor stored
        raise StepValidationError([StepIssue("", f"the answer is {len(text)} characters; the limit is "
                                                 f"{MAX_RAW_CHARS}: answer with one short JSON object")])
    cleaned = _FENCE.sub("", text.strip())
    try:
        return json.loads(cleaned, strict=False)
    except RecursionError:
        raise StepValidationError([StepIssue("", "the JSON is nested too deeply")]) from None
    except ValueError:
        pass
    start, end = cleaned.find("{"), cleaned.rfind("}")
    if start != -1 and end > start:
        try:
            return json.loads(cleaned[start:end + 1], strict=False)
        except RecursionError:
            raise StepValidationError([StepIssue("", "the JSON is nested too deeply")]) from None
        except ValueError:
            pass
    shown = text.strip()[:120] or "(empty answer)"
    raise StepValidationError([StepIssue("", f"the answer is not a JSON object: {shown!r}")])


class LLMPlanner:
    """Asks a chat model for the next step.

    ``max_repairs`` is how many times an invalid answer is sent back with the
    validation errors before :class:`PlannerError` is raised. The model's time
    is measured separately (``model_seconds``) so planner overhead can be told
    apart from inference.
    """

    name = "llm"

    def __init__(self, client: ChatModel, *, max_repairs: int = 2, include_image: bool = True,
                 image_format: str = "png", title: str = "Embodied Agent Planner", role: str = "",
                 agent: str = "", extra_rules: Sequence[str] = (), use_schema: bool = True,
                 max_history: int = 20) -> None:
        if max_repairs < 0:
            raise ValueError("max_repairs must be >= 0")
        self.client = client
        self.max_repairs = max_repairs
        self.include_image = include_image
        self.image_format = image_format
        self.title = title
        self.role = role
        self.agent = agent
        self.extra_rules = tuple(extra_rules)
        self.use_schema = use_schema
        self.max_history = max_history
        self._prompt_cache: tuple[int, str] | None = None
        self.last_messages: list["Message"] = []
        self.last_answers: list[str] = []
        self.model_seconds = 0.0  # time inside client.chat during the last next_step
        self.attempts = 0

    def reset(self) -> None:
        self.last_messages = []
        self.last_answers = []
        self.model_seconds = 0.0
        self.attempts = 0

    def _system(self, context: "PlanningContext") -> str:
        key = id(context.registry), len(context.registry)
        if self._prompt_cache is None or self._prompt_cache[0] != key:
            text = prompts.system_prompt(context.registry, title=self.title, role=self.role,
                                         agent=self.agent, extra_rules=self.extra_rules)
            self._prompt_cache = (key, text)  # type: ignore[assignment]
        return self._prompt_cache[1]

    def build_messages(self, context: "PlanningContext") -> list["Message"]:
        from ..models.openai_chat import system_message, user_message

        images = [context.observation] if (self.include_image and context.observation is not None) else []
        return [system_message(self._system(context)),
                user_message(prompts.user_prompt(context, max_history=self.max_history), images,
                             image_format=self.image_format)]

    def next_step(self, context: "PlanningContext") -> PlannerStep:
        from ..models.openai_chat import assistant_message, user_message

        messages = self.build_messages(context)
        schema = prompts.step_schema(context.registry) if self.use_schema else None
        self.last_answers = []
        self.model_seconds = 0.0
        error: Optional[StepValidationError] = None
        for attempt in range(1, self.max_repairs + 2):
            self.attempts = attempt
            started = time.perf_counter()
            completion = self.client.chat(messages, schema=schema, schema_name="planner_step")
            self.model_seconds += time.perf_counter() - started
            answer = _clipped(completion.text)  # what is kept and sent back: never more than the limit
            self.last_answers.append(answer)
            try:
                step = context.registry.validate_step(extract_json(completion.text)).step
            except StepValidationError as exc:
                if completion.finish_reason == "length":  # say why the JSON is broken, not only that it is
                    exc = StepValidationError([StepIssue("", "the answer was cut off at the token limit "
                                                             "(max_tokens); keep the analysis short"), *exc.issues])
                error = exc
                messages = messages + [assistant_message(answer), user_message(exc.feedback())]
                continue
            self.last_messages = messages
            return _numbered(step, context.step_number)
        self.last_messages = messages
        assert error is not None
        problems = "; ".join(str(i) for i in error.issues[:5])
        raise PlannerError(
            f"the model gave no valid step in {self.max_repairs + 1} attempts; last problems: {problems}. "
            "Use a stronger model, enable schema-constrained output (response_format) or raise max_repairs."
        )


def _clipped(text: str) -> str:
    if len(text) <= MAX_RAW_CHARS:
        return text
    return text[:2000] + f"... [{len(text) - 2000} more characters cut]"


def _numbered(step: PlannerStep, number: int) -> PlannerStep:
    # Models often copy the example's step_number; the loop's count is the truth.
    for call in step.calls:
        call.step_number = number
    return step


def make_llm_planner(client: Any = None, **options: Any) -> LLMPlanner:
    """Factory for the ``llm`` planner: options for :class:`OpenAIChatClient`
    (``base_url``, ``model``, ``timeout``, ``response_format``, ...) and for
    :class:`LLMPlanner` (``max_repairs``, ``include_image``, ...) may be mixed."""
    planner_keys = set(inspect.signature(LLMPlanner.__init__).parameters) - {"self", "client"}
    planner_opts = {k: v for k, v in options.items() if k in planner_keys}
    client_opts = {k: v for k, v in options.items() if k not in planner_keys}
    if client is None:
        from ..models.openai_chat import OpenAIChatClient

        try:
            client = OpenAIChatClient(**client_opts)
        except TypeError as exc:
            raise PlannerError(f"planner 'llm': bad option: {exc}") from None
    elif client_opts:
        raise PlannerError(f"planner 'llm': options {sorted(client_opts)} are unknown when a client is given")
    return LLMPlanner(client, **planner_opts)
