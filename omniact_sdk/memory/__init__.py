"""Adaptive hierarchical memory (paper §3.4): sensory frames, episodic
segments compressed at event boundaries, reflective constraints and failure
lessons, and a planner context assembled under a hard token budget.

Nothing here is imported by ``import omniact_sdk``; names resolve lazily so
that importing this package costs nothing until a name is used.
"""

from __future__ import annotations

from .._lazy import lazy_attributes


_LAZY = {
    "HierarchicalMemory": "omniact_sdk.memory.hierarchical",
    "open_memory": "omniact_sdk.memory.hierarchical",
    "MemoryContext": "omniact_sdk.memory.context",
    "Section": "omniact_sdk.memory.context",
    "STRATEGIES": "omniact_sdk.memory.strategies",
    "SensoryBuffer": "omniact_sdk.memory.sensory",
    "TokenCounter": "omniact_sdk.memory.tokens",
    "EstimatingTokenCounter": "omniact_sdk.memory.tokens",
    "CallableTokenCounter": "omniact_sdk.memory.tokens",
    "MemoryStore": "omniact_sdk.memory.store",
    "InMemoryStore": "omniact_sdk.memory.store",
    "MemoryStoreError": "omniact_sdk.memory.store",
    "SQLiteStore": "omniact_sdk.memory.sqlite_store",
    "Category": "omniact_sdk.memory.records",
    "EventRecord": "omniact_sdk.memory.records",
    "SummaryRecord": "omniact_sdk.memory.records",
    "ReflectionRecord": "omniact_sdk.memory.records",
    "UserRequest": "omniact_sdk.memory.events",
    "PlannerStepEvent": "omniact_sdk.memory.events",
    "SkillResultEvent": "omniact_sdk.memory.events",
    "Observation": "omniact_sdk.memory.events",
    "Failure": "omniact_sdk.memory.events",
    "Preference": "omniact_sdk.memory.events",
    "Note": "omniact_sdk.memory.events",
    "MemoryEvent": "omniact_sdk.memory.events",
    "parse_event": "omniact_sdk.memory.events",
    "BoundaryDetector": "omniact_sdk.memory.boundaries",
    "Compressor": "omniact_sdk.memory.compressor",
    "StructuredCompressor": "omniact_sdk.memory.compressor",
    "EpisodicSummary": "omniact_sdk.memory.compressor",
    "OpenAICompatibleCompressor": "omniact_sdk.memory.llm_compressor",
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
