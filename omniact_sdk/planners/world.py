"""What a deployment knows by name: devices, places, objects, containers.

The world is a ``dict[str, list[str]]`` (as in
:class:`~omniact_sdk.planners.base.PlanningContext`). An entry may carry
aliases after ``|``: ``"living room|living-room|lounge"``; the first name is
canonical and is what planners put into skill parameters. The defaults are the
paper's real-world setup (UR5e reading desk, Keenon home); a deployment
replaces any key with ``[settings.world]``::

    [settings.world]
    places = ["entrance|entrance area", "kitchen"]
    objects = ["umbrella", "keys"]
"""

from __future__ import annotations

from typing import Any, Mapping

WORLD_KEYS = ("devices", "places", "objects", "containers", "agents")

DEFAULT_WORLD: dict[str, list[str]] = {
    "devices": [
        "desk lamp|desk light|reading lamp|light|lamp",
        "living room light|living room lamp",
        "entrance light|entrance lamp|hallway light",
        "air conditioner|ac|air con|aircon",
        "audio player|speaker|music player",
        "water heater|boiler",
        "home mode controller|home controller|smart home controller",
    ],
    "places": [
        "entrance|entrance area|front door|entryway",
        "living room|lounge",
        "corner area|corner",
        "manipulation station|arm station|ur5e station",
        "kitchen",
        "bedroom",
        "home|charging dock|dock",
    ],
    "objects": [
        "pillbox|pill box|pill case|medicine box",
        "bowl",
        "bottle|water bottle",
        "sponge",
        "umbrella",
        "remote control|remote|tv remote",
        "cup|mug",
        "book",
        "water",
    ],
    "containers": [
        "tray",
        "basket",
        "table|desk",
        "sofa|couch",
        "shelf",
        "plate",
    ],
    "agents": ["ur5e arm|arm|ur5e", "keenon robot|keenon|robot"],
}


def default_world() -> dict[str, list[str]]:
    return {k: list(v) for k, v in DEFAULT_WORLD.items()}


def world_from_settings(settings: Mapping[str, Any]) -> dict[str, list[str]]:
    """The default world with the keys a deployment's ``[settings.world]`` sets replaced."""
    world = default_world()
    table = settings.get("world") or {}
    if not isinstance(table, Mapping):
        from ..errors import ConfigError

        raise ConfigError("settings.world: must be a table of name lists, e.g. places = [\"kitchen\"]")
    for key, names in table.items():
        if not isinstance(names, (list, tuple)) or not all(isinstance(n, str) for n in names):
            from ..errors import ConfigError

            raise ConfigError(f"settings.world.{key}: must be a list of names (strings)")
        world[str(key)] = [n for n in names if n.strip()]
    return world


def names_of(entry: str) -> list[str]:
    """``"living room|lounge"`` -> ``["living room", "lounge"]``."""
    return [n.strip() for n in entry.split("|") if n.strip()]


def canonical(entry: str) -> str:
    names = names_of(entry)
    return names[0] if names else entry.strip()
