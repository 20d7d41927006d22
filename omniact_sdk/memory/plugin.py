"""Built-in registrations of the memory subsystem (plugin ``core``): the
``sqlite`` and ``memory`` backends and the ``store_memory`` skill.

Import stays cheap: stores are imported inside their factories.
"""

from __future__ import annotations

import re

from typing import Any, Callable

from pydantic import Field, field_validator, model_validator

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

    @model_validator(mode="after")
    def _category_from_content(self) -> "StoreMemoryParams":
        if "category" not in self.model_fields_set or self.category is None:
            self.category = category_of(self.content)
        return self


_FORBIDDEN = re.compile(r"\ballerg|\b(?:can't|cannot|can not|don't|do not|never|mustn't|shouldn't|isn't allowed to)\s+"
                        r"(?:eat|drink|have|take|be given)\b", re.I)
_LIKES = re.compile(r"\b(?:prefers?|likes?|loves?|enjoys?|favou?rite|rather)\b", re.I)
_RULE = re.compile(r"^\s*(?:always|never|from now on|whenever|every time|don't ever)\b|\b(?:always|never)\b", re.I)


def category_of(content: str) -> Category:
    """The category a stored sentence's own words give, when no one named one."""
    if _FORBIDDEN.search(content):
        return Category.FORBIDDEN_ITEM
    if _RULE.search(content):
        return Category.DECISION_RULE
    if _LIKES.search(content):
        return Category.SOFT_PREFERENCE
    return Category.FACT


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
    # The content keeps the user's words ("I don't drink coffee after 3pm", not "coffee after
    # 3pm"); the category follows from them when the caller gives none (StoreMemoryParams).
    sentences = (
        "(remember|note|keep in mind) [that] {content}",
        "from now on {content}",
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
