"""omniact-sdk: one action space, closed-loop execution and hierarchical memory
for embodied agents that act on web tools, smart-home devices and robots.

The package imports nothing heavy at import time; submodules are loaded on first
attribute access so that ``import omniact_sdk`` stays fast on small appliances.
"""

from __future__ import annotations

from ._lazy import lazy_attributes


__version__ = "0.1.0"

# Public name -> submodule that defines it. Resolved lazily by __getattr__.
_LAZY = {
    "Skill": "omniact_sdk.skills",
    "SkillContext": "omniact_sdk.skills",
    "SkillParams": "omniact_sdk.skills",
    "SkillRegistry": "omniact_sdk.skills",
    "skill": "omniact_sdk.skills",
    "ActionType": "omniact_sdk.actions",
    "Domain": "omniact_sdk.actions",
    "ResultCode": "omniact_sdk.actions",
    "SkillResult": "omniact_sdk.actions",
    "PlannerStep": "omniact_sdk.actions",
    "SkillCall": "omniact_sdk.actions",
    "PluginHost": "omniact_sdk.plugins",
    "make_plugin_host": "omniact_sdk.plugins",
    "hookimpl": "omniact_sdk.plugins",
    "Deployment": "omniact_sdk.config",
    "load_deployment": "omniact_sdk.config",
}

__all__ = ["__version__", *sorted(_LAZY)]


__getattr__, __dir__ = lazy_attributes(__name__, _LAZY, globals())
