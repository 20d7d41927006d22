"""Regenerate ``omniact_iot_mqtt/data/ha_abbreviations.json`` from Home
Assistant's published table (``homeassistant/components/mqtt/abbreviations.py``
in home-assistant/core). The file is read as data (``ast.literal_eval``),
never imported or executed.

    python plugins/iot_mqtt/scripts/gen_ha_abbreviations.py PATH/abbreviations.py COMMIT

Keys newer than that table which device-based discovery needs are kept in
SUPPLEMENT below, each documented on Home Assistant's MQTT page.
"""

from __future__ import annotations

import ast
import json
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "omniact_iot_mqtt" / "data" / "ha_abbreviations.json"

# Documented on https://www.home-assistant.io/integrations/mqtt/ (device-based discovery,
# origin, power command template, kelvin colour temperature) but newer than the recorded table.
SUPPLEMENT = {
    "abbreviations": {"cmps": "components", "o": "origin", "p": "platform",
                      "pow_cmd_tpl": "power_command_template", "clr_temp_k": "color_temp_kelvin",
                      "max_k": "max_kelvin", "min_k": "min_kelvin"},
    "device": {"mdl_id": "model_id", "sn": "serial_number"},
    "origin": {"name": "name", "sw": "sw_version", "url": "support_url"},
}


def tables(source: str) -> dict[str, dict[str, str]]:
    found: dict[str, dict[str, str]] = {}
    for node in ast.parse(source).body:
        if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            found[node.targets[0].id] = ast.literal_eval(node.value)
    return {"abbreviations": found["ABBREVIATIONS"], "device": found["DEVICE_ABBREVIATIONS"],
            "origin": found.get("ORIGIN_ABBREVIATIONS", {})}


def main(path: str, commit: str) -> None:
    table = tables(Path(path).read_text())
    out: dict[str, object] = {"source": f"home-assistant/core@{commit} homeassistant/components/mqtt/abbreviations.py",
                              "supplement": SUPPLEMENT}
    for part, entries in table.items():
        merged = {**entries, **{k: v for k, v in SUPPLEMENT[part].items() if k not in entries}}
        out[part] = dict(sorted(merged.items()))
    OUT.write_text(json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {OUT} ({len(out['abbreviations'])} + {len(out['device'])} + {len(out['origin'])} entries)")


if __name__ == "__main__":
    main(*sys.argv[1:3])
