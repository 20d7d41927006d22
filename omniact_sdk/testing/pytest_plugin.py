"""pytest fixtures for plugin authors (loaded automatically when omniact-sdk is
installed). They build fresh objects per test; nothing global leaks.

``make_plugin_host(*names, plugins={}, builtins=True)``
    a :class:`~omniact_sdk.plugins.PluginHost` with only the named entry points
    (globs allowed) plus the given plugin objects; strict, so a failing plugin
    fails the test; ignores the ``OMNIACT_*`` variables of the shell.
``skill_registry``
    an empty :class:`~omniact_sdk.skills.SkillRegistry`.
``skill_context``
    a :class:`~omniact_sdk.skills.SkillContext` with no devices.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Mapping

import pytest

if TYPE_CHECKING:
    from omniact_sdk.plugins import PluginHost
    from omniact_sdk.skills import SkillContext, SkillRegistry


@pytest.fixture
def make_plugin_host() -> Callable[..., "PluginHost"]:
    from omniact_sdk.plugins import PluginHost

    def make(*names: str, plugins: Mapping[str, Any] | None = None, builtins: bool = True,
             strict: bool = True) -> "PluginHost":
        host = PluginHost(autoload=bool(names), only=list(names), strict=strict, builtins=builtins, environ={})
        for name, obj in (plugins or {}).items():
            host.register(obj, name=name)
        return host

    return make


@pytest.fixture
def skill_registry() -> "SkillRegistry":
    from omniact_sdk.skills import SkillRegistry

    return SkillRegistry()


@pytest.fixture
def skill_context() -> "SkillContext":
    from omniact_sdk.skills import SkillContext

    return SkillContext()
