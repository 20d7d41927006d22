"""Plugin discovery through real entry points: lazy, once, isolated failures,
block list, autoload switch, strict mode, CLI reporting."""

from __future__ import annotations

import json

import pytest

from omniact_sdk.errors import DuplicateNameError, PluginError
from omniact_sdk.plugins import PluginHost, hookimpl


def _host(**kw):
    kw.setdefault("environ", {})
    return PluginHost(**kw)


def _record(host, name):
    return next(r for r in host.records() if r.name == name)


def test_entry_point_plugin_is_discovered_with_its_distribution(plugin_site, on_path):
    on_path(plugin_site)
    host = _host()
    assert "echo" in host.skills()
    rec = _record(host, "test.good")
    assert (rec.distribution, rec.version, rec.status) == ("omniact-test-good", "1.2.3", "loaded")
    assert rec.provides == {"skills": ["echo"]}


def test_broken_import_is_reported_and_skipped(plugin_site, on_path):
    on_path(plugin_site)
    host = _host()
    registry = host.skills()
    rec = _record(host, "test.broken")
    assert rec.status == "failed"
    assert "broken on purpose" in rec.error
    assert "echo" in registry  # the good plugin still works


def test_failing_registration_keeps_nothing_of_that_plugin(plugin_site, on_path):
    on_path(plugin_site)
    host = _host()
    registry = host.skills()
    assert "half_registered" not in registry
    rec = _record(host, "test.halfway")
    assert rec.status == "failed" and "blew up" in rec.error
    assert "echo" in registry and "speak" in registry


def test_discovery_happens_once_and_lazily(plugin_site, on_path, monkeypatch):
    on_path(plugin_site)
    from importlib import metadata

    calls = []
    real = metadata.entry_points

    def counting(**kw):
        calls.append(kw)
        return real(**kw)

    monkeypatch.setattr(metadata, "entry_points", counting)
    host = _host()
    assert calls == []  # nothing loaded at construction
    host.skills()
    host.skills()
    host.records()
    assert len(calls) == 1


def test_block_list_with_globs_from_env(plugin_site, on_path):
    on_path(plugin_site)
    host = _host(environ={"OMNIACT_BLOCK_PLUGINS": "test.good, test.b*"})
    registry = host.skills()
    assert "echo" not in registry
    assert _record(host, "test.good").status == "blocked"
    assert _record(host, "test.broken").status == "blocked"


def test_only_list_allows_just_the_named(plugin_site, on_path):
    on_path(plugin_site)
    host = _host(only=["test.good"])
    assert "echo" in host.skills()
    assert _record(host, "test.halfway").status == "blocked"


def test_autoload_off_from_env(plugin_site, on_path):
    on_path(plugin_site)
    host = _host(environ={"OMNIACT_DISABLE_PLUGIN_AUTOLOAD": "1"})
    assert "echo" not in host.skills()
    assert [r.name for r in host.records()] == ["core"] or all(
        r.status == "builtin" for r in host.records())


def test_strict_mode_raises_on_broken_import(plugin_site, on_path):
    on_path(plugin_site)
    host = _host(environ={"OMNIACT_STRICT_PLUGINS": "1"}, only=["test.broken"])
    with pytest.raises(PluginError, match="broken on purpose"):
        host.skills()


def test_strict_mode_raises_on_failing_registration(plugin_site, on_path):
    on_path(plugin_site)
    host = _host(strict=True, only=["test.halfway"])
    with pytest.raises(PluginError, match="blew up"):
        host.skills()


def test_hand_registered_plugin_and_duplicate_name():
    host = _host(autoload=False)

    class Mine:
        @hookimpl
        def omniact_register_drivers(self, register):
            register("mine.arm", object)

    host.register(Mine(), name="mine")
    assert host.drivers() == {"mine.arm": object}
    with pytest.raises(DuplicateNameError):
        host.register(Mine(), name="mine")


def test_a_plugin_cannot_replace_a_core_skill():
    from omniact_sdk.builtin import Speak

    class Copycat:
        @hookimpl
        def omniact_register_skills(self, register):
            register(Speak())

    host = _host(autoload=False)
    host.register(Copycat(), name="copycat")
    registry = host.skills()
    assert registry.owner("speak") == "core"
    rec = _record(host, "copycat")
    assert rec.status == "conflict" and "belongs to the built-in core" in rec.error
    assert [str(c.label) for c in host.conflicts] == ["speak"]


def test_hosts_do_not_share_state():
    class A:
        @hookimpl
        def omniact_register_planners(self, register):
            register("a", dict)

    one, two = _host(autoload=False), _host(autoload=False)
    one.register(A(), name="a")
    assert "a" in one.planners()
    assert "a" not in two.planners()


# -- the real CLI with a broken plugin installed ------------------------------


@pytest.fixture
def only_test_plugins(tmp_path):
    """A deployment file that limits discovery to the test distributions, so the
    CLI tests do not depend on which bundled plugins are installed."""
    path = tmp_path / "deployment.toml"
    path.write_text('[plugins]\nonly = ["test.*"]\n')
    return str(path)


def test_cli_lists_broken_plugin_and_keeps_working(plugin_site, run_cli, only_test_plugins):
    proc = run_cli("plugins", "--json", "--config", only_test_plugins, site=plugin_site)
    assert proc.returncode == 0, proc.stderr
    records = {r["name"]: r for r in json.loads(proc.stdout)}
    assert records["test.broken"]["status"] == "failed"
    assert "broken on purpose" in records["test.broken"]["error"]
    assert records["test.good"]["status"] == "loaded"
    assert "skipped" in proc.stderr  # a warning names the broken plugin

    skills = run_cli("skills", "--json", "--config", only_test_plugins, site=plugin_site)
    assert skills.returncode == 0, skills.stderr
    assert "echo" in {s["name"] for s in json.loads(skills.stdout)}


def test_cli_strict_mode_fails_on_broken_plugin(plugin_site, run_cli, only_test_plugins):
    proc = run_cli("skills", "--config", only_test_plugins, site=plugin_site, env={"OMNIACT_STRICT_PLUGINS": "1"})
    assert proc.returncode == 2
    assert "test.broken" in proc.stderr or "test.halfway" in proc.stderr
    proc = run_cli("plugins", "--strict", "--config", only_test_plugins, site=plugin_site)
    assert proc.returncode == 2 and "failed" in proc.stderr
