"""The names of the paper's real-world setup (UR5e reading desk, Keenon home),
for planner tests and benchmarks that plan without starting a deployment. A
deployment's own names come from its plugins (``omniact_world_names``)."""

from __future__ import annotations

__all__ = ["PAPER_WORLD", "paper_world"]

PAPER_WORLD: dict[str, list[str]] = {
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


def paper_world() -> dict[str, list[str]]:
    """A fresh copy of :data:`PAPER_WORLD`."""
    return {k: list(v) for k, v in PAPER_WORLD.items()}
