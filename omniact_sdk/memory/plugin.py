"""Built-in registrations of the memory subsystem (plugin ``core``): the
``sqlite`` and ``memory`` backends and the ``store_memory`` skill.

Import stays cheap: stores are imported inside their factories.
"""

from __future__ import annotations

from typing import Any, Callable

from pydantic import Field, field_validator

from ..actions import ActionType, Domain, ResultCode, SkillResult
from ..plugins import hookimpl
from ..skills import Skill, SkillContext, SkillParams
from .records import Category

DEFAULT_PATH = "~/.local/share/omniact/memory.db"


def sqlite_backend(path: str = DEFAULT_PATH, synchronous: str = "NORMAL", check_integrity: bool = True) -> Any:
    """``[memory] backend = "sqlite"``; ``options = { path = "...", synchronous = "FULL" }``."""
    from .sqlite_store import SQLiteStore

    return SQLiteStore(path, synchronous=synchronous, check_integrity=check_integrity)


def memory_backend() -> Any:
    """``[memory] backend = "memory"``: nothing survives the process (tests, demos)."""
    from .store import InMemoryStore

    return InMemoryStore()


class StoreMemoryParams(SkillParams):
    content: str = Field(min_length=1, max_length=1000,
                         description="The preference, constraint or fact, in the user's words where possible.")
    scope: str = Field(default="user", min_length=1, max_length=64,
                       description="Whom or what it applies to: user, household, a person's name, a device.")
    category: Category = Field(default=Category.FACT,
                               description="hard_preference (must hold), soft_preference, current_need, "
                                           "time_constraint, forbidden_item, decision_rule, "
                                           "stable_user_preference, priority_order or fact.")

    @field_validator("category", mode="before")
    @classmethod
    def _category(cls, v: Any) -> Category:
        return Category.FACT if v is None else Category.parse(v)

    @field_validator("scope", mode="before")
    @classmethod
    def _scope(cls, v: Any) -> Any:
        return "user" if v is None else v

    @field_validator("content")
    @classmethod
    def _content(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("content must not be blank")
        return v.strip()


class StoreMemory(Skill):
    """Store a durable user preference or operational fact in long-term memory,
    only when explicitly relevant. Earlier items are kept: a later preference
    adds to an earlier one instead of replacing it."""

    name = "store_memory"
    action_type = ActionType.TOOL
    domain = Domain.CYBER
    Params = StoreMemoryParams
    examples = (
        'remember that <I take my medicine at 9 pm>',
        'please remember <my daughter is allergic to nuts>',
        'keep in mind that <I like the lights dim in the evening>',
        'note that <the plants need water on Mondays>',
        "don't forget that <guests arrive on Friday>",
        'from now on <always ask before playing music>',
    )
    sentences = (
        "(remember|note|keep in mind) [that] {content}",
        "(remember|note) [that] I (prefer|like|love) {content}|category=soft_preference",
        "(remember|note) [that] I (can't|cannot|don't|do not|never) (eat|drink|have|take) {content}"
        "|category=forbidden_item",
        "(remember|note) [that] I am allergic to {content}|category=forbidden_item",
        "(from now on|always) {content}|category=decision_rule",
        "(I|we) (prefer|like) {content}|category=soft_preference",
        "I('m| am) allergic to {content}|category=forbidden_item",
    )

    def execute(self, params: StoreMemoryParams, ctx: SkillContext) -> SkillResult:
        memory = ctx.resources.get("memory")
        if memory is None or not hasattr(memory, "record"):
            return SkillResult.failure(
                ResultCode.UNAVAILABLE,
                "no memory is configured: add a [memory] section to the deployment (backend = \"sqlite\") "
                "so that the runtime puts its HierarchicalMemory in ctx.resources['memory']",
                content=params.content)
        from .events import Preference

        before = len(memory.reflections())
        try:
            event_id = memory.record(Preference(content=params.content, category=params.category,
                                                scope=params.scope, source="store_memory"))
        except Exception as exc:  # a full disk or a locked file is a result, not a crash
            return SkillResult.failure(ResultCode.UNAVAILABLE, f"memory store failed: {exc}",
                                       content=params.content)
        new = len(memory.reflections()) > before
        return SkillResult.success("stored" if new else "already stored", content=params.content,
                                   category=params.category.value, scope=params.scope, event_id=event_id)


@hookimpl
def omniact_register_memory_backends(register: Callable[[str, Callable[..., Any]], None]) -> None:
    register("sqlite", sqlite_backend)
    register("memory", memory_backend)


@hookimpl
def omniact_register_skills(register: Callable[[Skill], None]) -> None:
    register(StoreMemory())
