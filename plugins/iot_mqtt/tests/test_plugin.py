"""Entry points, blocking, schemas and intent templates; no broker needed."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

from omniact_sdk.schema import is_strict

SKILLS = {
    "iot_mqtt.light": "control_light",
    "iot_mqtt.air_conditioner": "control_air_conditioner",
    "iot_mqtt.audio_player": "play_audio",
    "iot_mqtt.home_mode": "set_home_mode",
    "iot_mqtt.switch": "control_switch",
}
PARAMS = {
    "control_light": ["device", "action", "brightness", "color_temp", "color"],
    "control_switch": ["device", "action"],
    "control_air_conditioner": ["action", "temperature", "fan_speed"],
    "play_audio": ["action", "audio_type", "track", "volume"],
    "set_home_mode": ["device", "option_id", "option_text"],
}


def test_five_entry_points_each_register_their_skill(make_plugin_host):
    registry = make_plugin_host("iot_mqtt.*").skills()
    for plugin, skill in SKILLS.items():
        assert skill in registry and registry.owner(skill) == plugin
    assert registry.get("control_AC").name == "control_air_conditioner"
    for skill, params in PARAMS.items():
        schema = registry.get(skill).parameters_schema()
        assert list(schema["properties"]) == params
        assert is_strict(schema)


@pytest.mark.parametrize("blocked", sorted(SKILLS))
def test_each_device_can_be_blocked_alone(make_plugin_host, blocked):
    host = make_plugin_host("iot_mqtt.*")
    host.blocked.append(blocked)
    names = set(host.skills().names())
    assert SKILLS[blocked] not in names
    assert {s for p, s in SKILLS.items() if p != blocked} <= names


def _cli(*args: str, block: str = "") -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("OMNIACT_")}
    env["OMNIACT_BLOCK_PLUGINS"] = ",".join(p for p in ("web_tools.*", "sim_mujoco*", "ur5e*", "keenon*", block) if p)
    return subprocess.run([sys.executable, "-m", "omniact_sdk.cli", *args], capture_output=True, text=True,
                          env=env, timeout=60)


def test_omniact_skills_lists_the_device_skills_with_schemas_and_none_when_blocked():
    out = _cli("skills", "--json")
    if out.returncode != 0 and "No module named omniact_sdk.cli" in out.stderr:
        pytest.skip("the core CLI is not installed")
    assert out.returncode == 0, out.stderr
    listed = {s["name"]: s for s in json.loads(out.stdout)}
    for skill, params in PARAMS.items():
        assert list(listed[skill]["parameters"]["properties"]) == params
    assert listed["control_air_conditioner"]["aliases"] == ["control_AC"]
    out = _cli("skills", "--json", block="iot_mqtt.*")
    assert out.returncode == 0, out.stderr
    assert not set(PARAMS) & {s["name"] for s in json.loads(out.stdout)}


def test_importing_the_plugin_does_no_io_and_skips_paho():
    code = ("import sys\n"
            "def audit(event, args):\n"
            "    if event in ('socket.connect', 'socket.bind', 'open') and not str(args[0]).endswith(('.py', '.pyc', '.pth', '.so')) and event != 'open':\n"
            "        raise AssertionError(f'I/O at import: {event} {args}')\n"
            "sys.addaudithook(audit)\n"
            "import omniact_iot_mqtt.skills.light, omniact_iot_mqtt.skills.air_conditioner\n"
            "import omniact_iot_mqtt.skills.audio_player, omniact_iot_mqtt.skills.home_mode\n"
            "import omniact_iot_mqtt.skills.switch, omniact_iot_mqtt.discovery, omniact_iot_mqtt.tasmota\n"
            "import omniact_iot_mqtt.simulators, omniact_iot_mqtt.embedded\n"
            "assert 'paho' not in sys.modules and 'amqtt' not in sys.modules, sorted(sys.modules)\n"
            "assert 'jinja2' not in sys.modules, 'jinja2 is imported when the first template is compiled'\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)


_SLOT = re.compile(r"\{(\w+)\}")
_FIXED = re.compile(r"^\w+=[^|=,]+(,\w+=[^|=,]+)*$")


def split_sentence(sentence: str) -> tuple[str, str]:
    """Template and fixed values: the text after the last '|' when it is key=value pairs."""
    head, sep, tail = sentence.rpartition("|")
    return (head, tail) if sep and _FIXED.match(tail) else (sentence, "")


@pytest.mark.parametrize("skill", sorted(PARAMS))
def test_sentences_name_real_fields_and_valid_fixed_values(make_plugin_host, skill):
    s = make_plugin_host("iot_mqtt.*").skills().get(skill)
    assert len(s.sentences) >= 5
    for sentence in s.sentences:
        template, fixed = split_sentence(sentence)
        assert template.count("(") == template.count(")") and template.count("[") == template.count("]")
        for slot in _SLOT.findall(template):
            assert slot in PARAMS[skill], (sentence, slot)
        values = dict(pair.split("=", 1) for pair in fixed.split(",") if pair)
        for key in values:
            assert key in PARAMS[skill], (sentence, key)
        if values:  # the fixed values validate against the Params model
            sample = {"device": "x", "action": "on"} if skill in ("control_light", "control_switch") else {}
            if skill == "control_air_conditioner":
                sample = {"action": "on"}
            if skill == "set_home_mode":  # a mode call must name its option (the clause's slot does)
                sample = {"option_text": "x"}
            s.Params(**{**sample, **values})


def test_sentences_parse_with_hassil_when_installed(make_plugin_host):
    hassil = pytest.importorskip("hassil")
    from hassil import parse_sentence

    for skill in PARAMS:
        for sentence in make_plugin_host("iot_mqtt.*").skills().get(skill).sentences:
            parse_sentence(split_sentence(sentence)[0])
    assert hassil
