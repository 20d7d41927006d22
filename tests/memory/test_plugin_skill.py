"""Built-in registration: the sqlite/memory backends and the store_memory skill."""

from __future__ import annotations

from omniact_sdk.actions import ResultCode
from omniact_sdk.memory import HierarchicalMemory, InMemoryStore, SQLiteStore
from omniact_sdk.memory.records import Category, ReflectionKind
from omniact_sdk.plugins import PluginHost
from omniact_sdk.skills import SkillContext


def _host() -> PluginHost:
    return PluginHost(autoload=False)


def test_backends_are_registered_and_build_stores(tmp_path):
    backends = _host().memory_backends()
    assert {"sqlite", "memory"} <= set(backends)
    assert isinstance(backends["memory"](), InMemoryStore)
    store = backends["sqlite"](path=str(tmp_path / "m.db"))
    assert isinstance(store, SQLiteStore)
    store.close()


def test_store_memory_has_the_papers_signature_and_validates():
    registry = _host().skills()
    skill = registry.get("store_memory")
    assert skill.action_type.value == "tool" and skill.domain.value == "cyber"
    assert list(skill.parameters_schema()["properties"]) == ["content", "scope", "category"]
    step = registry.validate_step({"next_step": {"action": "store_memory", "parameters": {
        "content": "no sugar", "scope": "user", "category": "hard_preferences"}}})
    assert step.calls[0].params.category is Category.HARD_PREFERENCE


def test_store_memory_writes_reflective_memory(t0):
    mem = HierarchicalMemory()
    registry = _host().skills()
    skill = registry.get("store_memory")
    ctx = SkillContext(resources={"memory": mem})
    params = skill.Params(content="Leo is allergic to peanuts", scope="Leo", category="forbidden_item")
    result = skill.execute(params, ctx)
    assert result.ok and result.message == "stored"
    assert skill.execute(params, ctx).message == "already stored"
    [r] = mem.reflections(ReflectionKind.PREFERENCE)
    assert (r.content, r.scope, r.category) == ("Leo is allergic to peanuts", "Leo", Category.FORBIDDEN_ITEM)
    assert "allergic to peanuts" in mem.context("order snacks").text


def test_store_memory_without_memory_is_unavailable_with_advice():
    skill = _host().skills().get("store_memory")
    result = skill.execute(skill.Params(content="x", scope="user", category="fact"), SkillContext())
    assert result.code is ResultCode.UNAVAILABLE
    assert "[memory]" in result.message


def test_store_memory_reports_a_failing_store(tmp_path):
    mem = HierarchicalMemory(SQLiteStore(tmp_path / "m.db"))
    mem.close()
    skill = _host().skills().get("store_memory")
    result = skill.execute(skill.Params(content="x", scope="user", category="fact"),
                           SkillContext(resources={"memory": mem}))
    assert result.code is ResultCode.UNAVAILABLE and "memory store failed" in result.message


def test_importing_the_package_does_not_import_memory():
    import subprocess
    import sys

    code = "import sys, omniact_sdk; print(any(m.startswith('omniact_sdk.memory') for m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_store_memory_category_follows_the_users_words_unless_given() -> None:
    from omniact_sdk.memory.plugin import StoreMemoryParams
    from omniact_sdk.memory.records import Category

    assert StoreMemoryParams(content="I don't drink coffee after 3pm").category is Category.FORBIDDEN_ITEM
    assert StoreMemoryParams(content="grandma is allergic to peanuts").category is Category.FORBIDDEN_ITEM
    assert StoreMemoryParams(content="always ask me before you throw anything away").category is Category.DECISION_RULE
    assert StoreMemoryParams(content="my favorite color is blue").category is Category.SOFT_PREFERENCE
    assert StoreMemoryParams(content="my sister visits on Sundays").category is Category.FACT
    assert StoreMemoryParams(content="no sugar", category="hard_preference").category is Category.HARD_PREFERENCE
