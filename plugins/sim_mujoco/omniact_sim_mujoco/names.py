"""Planner-facing names of a scene: ``"canonical|alias|..."`` per object,
container or place (the format of ``PlanningContext.world``)."""

from __future__ import annotations

from typing import Union

from .scene import KIND_ALIASES, HomeScene, TabletopScene


def _label(name: str, *extra: str) -> str:
    spaced = name.replace("_", " ")
    return "|".join(dict.fromkeys([spaced, name, *extra]))


def scene_names(scene: Union[TabletopScene, HomeScene]) -> dict[str, list[str]]:
    kind_aliases: dict[str, list[str]] = {}
    for alias, kind in KIND_ALIASES.items():
        kind_aliases.setdefault(kind, []).append(alias.replace("_", " "))
    objects: list[str] = []
    for obj in scene.objects:
        extra = [obj.kind] if obj.kind != obj.name else []
        extra += kind_aliases.get(obj.kind, [])
        label = _label(obj.name, *extra)
        if label not in objects:
            objects.append(label)
    if isinstance(scene, TabletopScene):
        return {"objects": objects, "containers": [_label(c.name) for c in scene.containers]}
    places = [_label(p.name) for p in scene.places]
    furniture = [_label(f.name) for f in scene.furniture]
    return {"objects": objects, "places": places, "furniture": furniture, "located": located(scene)}


def located(scene: HomeScene) -> list[str]:
    """``"thing=place"``: the named place nearest to each piece of furniture, and
    the place of the furniture each object starts on, so that a planner can send
    the base to look ("is the book on the coffee table?" -> the living room)."""
    def nearest(x: float, y: float) -> str:
        return min(scene.places, key=lambda p: (p.x - x) ** 2 + (p.y - y) ** 2).name.replace("_", " ")

    where = {f.name: nearest(f.x, f.y) for f in scene.furniture}
    out = [f"{name.replace('_', ' ')}={place}" for name, place in where.items()]
    for obj in scene.objects:
        place = where.get(obj.support) or nearest(obj.x, obj.y)
        out.append(f"{obj.name.replace('_', ' ')}={place}")
    return out
