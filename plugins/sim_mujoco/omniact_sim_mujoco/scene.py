"""Scene descriptions as data: which objects, containers, furniture and places a
scene has, and where they start. Task suites vary them with a seed
(:func:`tabletop_scene`, :func:`home_scene`) or write them by hand; the MJCF is
generated from them (:mod:`.mjcf_tabletop`, :mod:`.mjcf_home`).

Units: metres, radians, kilograms. Tabletop coordinates are the robot base
frame (the arm stands at the origin on the table top, z = 0). Home coordinates
are the floor plan (z = 0 is the floor).
"""

from __future__ import annotations

import math
import random
from typing import Literal, Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator

__all__ = [
    "OBJECT_KINDS",
    "CameraSpec",
    "ContainerSpec",
    "FurnitureSpec",
    "HomeScene",
    "ObjectSpec",
    "PlaceSpec",
    "RoomSpec",
    "TabletopScene",
    "home_scene",
    "tabletop_scene",
]

RGBA = tuple[float, float, float, float]


class _Data(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class ObjectKind(_Data):
    """Geometry of one object class. ``size`` is shape-specific: box half sizes
    (x, y, z); for cylinders/vessels (radius, half height)."""

    shape: Literal["box", "cylinder", "vessel", "bottle", "umbrella"]
    size: tuple[float, ...]
    mass: float
    rgba: RGBA
    friction: float = 1.0

    @property
    def half_height(self) -> float:
        if self.shape == "box":
            return self.size[2]
        return self.size[1]

    @property
    def grip_width(self) -> float:
        """Width across the narrow horizontal axis (what the fingers close on)."""
        if self.shape == "box":
            return 2 * min(self.size[0], self.size[1])
        return 2 * self.size[0]


#: The everyday object classes of the paper's workspace (and two of the home).
OBJECT_KINDS: dict[str, ObjectKind] = {
    "pillbox": ObjectKind(shape="box", size=(0.035, 0.018, 0.014), mass=0.05, rgba=(0.95, 0.55, 0.1, 1)),
    "bowl": ObjectKind(shape="vessel", size=(0.035, 0.022), mass=0.09, rgba=(0.9, 0.9, 0.95, 1)),
    "bottle": ObjectKind(shape="bottle", size=(0.025, 0.075), mass=0.15, rgba=(0.2, 0.55, 0.95, 1)),
    "sponge": ObjectKind(shape="box", size=(0.045, 0.03, 0.016), mass=0.02, rgba=(0.98, 0.85, 0.15, 1)),
    "cup": ObjectKind(shape="vessel", size=(0.03, 0.04), mass=0.08, rgba=(0.85, 0.2, 0.25, 1)),
    "book": ObjectKind(shape="box", size=(0.075, 0.032, 0.013), mass=0.18, rgba=(0.25, 0.6, 0.3, 1)),
    "remote": ObjectKind(shape="box", size=(0.08, 0.025, 0.011), mass=0.12, rgba=(0.12, 0.12, 0.14, 1)),
    "umbrella": ObjectKind(shape="umbrella", size=(0.04, 0.42), mass=0.4, rgba=(0.15, 0.25, 0.75, 1)),
}

#: Names a user or planner may say for a class ("water" is the paper's bottle).
KIND_ALIASES: dict[str, str] = {"water": "bottle", "water_bottle": "bottle", "pill_box": "pillbox",
                                "pills": "pillbox", "mug": "cup", "remote_control": "remote"}


class ObjectSpec(_Data):
    """One object instance: class, where it starts (x, y, yaw) and on what."""

    name: str
    kind: str
    x: float
    y: float
    yaw: float = 0.0
    support: str = Field(description="container/furniture/place it starts on")
    rgba: Optional[RGBA] = None

    @model_validator(mode="after")
    def _known_kind(self) -> "ObjectSpec":
        if self.kind not in OBJECT_KINDS:
            raise ValueError(f"object {self.name!r}: unknown kind {self.kind!r}; known: {', '.join(OBJECT_KINDS)}")
        return self

    @property
    def geometry(self) -> ObjectKind:
        return OBJECT_KINDS[self.kind]

    @property
    def color(self) -> RGBA:
        return self.rgba or self.geometry.rgba


class ContainerSpec(_Data):
    """A tray, basket or marked table area: inner footprint and wall height."""

    name: str
    kind: Literal["tray", "basket", "area"]
    x: float
    y: float
    half_x: float
    half_y: float
    wall: float = Field(default=0.02, description="wall height above the floor of the container (m)")
    floor: float = Field(default=0.008, description="thickness of its floor (m)")
    rgba: RGBA = (0.55, 0.4, 0.25, 1)

    def contains_xy(self, x: float, y: float, margin: float = 0.0) -> bool:
        return abs(x - self.x) <= self.half_x + margin and abs(y - self.y) <= self.half_y + margin


class CameraSpec(_Data):
    name: str
    pos: tuple[float, float, float]
    target: tuple[float, float, float]
    fovy: float = 55.0


class TabletopScene(_Data):
    """The UR5e workspace: table, containers, objects, third-person cameras
    (the wrist camera is part of the arm)."""

    name: str = "tabletop"
    seed: Optional[int] = None
    containers: tuple[ContainerSpec, ...]
    objects: tuple[ObjectSpec, ...]
    cameras: tuple[CameraSpec, ...]
    table_half: tuple[float, float] = (0.6, 0.75)
    table_center: tuple[float, float] = (0.35, 0.0)
    table_height: float = 0.75

    @model_validator(mode="after")
    def _unique(self) -> "TabletopScene":
        _check_unique("object", [o.name for o in self.objects])
        _check_unique("container", [c.name for c in self.containers])
        names = {c.name for c in self.containers}
        for o in self.objects:
            if o.support not in names:
                raise ValueError(f"object {o.name!r} starts on {o.support!r}, which is not a container of the scene")
        return self

    def container(self, name: str) -> ContainerSpec:
        for c in self.containers:
            if c.name == name:
                return c
        raise KeyError(name)


def _check_unique(what: str, names: list[str]) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            raise ValueError(f"duplicate {what} name {n!r}")
        seen.add(n)


DEFAULT_CONTAINERS = (
    ContainerSpec(name="tray", kind="tray", x=0.42, y=-0.32, half_x=0.17, half_y=0.125, wall=0.02,
                  rgba=(0.3, 0.3, 0.34, 1)),
    ContainerSpec(name="basket", kind="basket", x=0.42, y=0.34, half_x=0.15, half_y=0.12, wall=0.08,
                  rgba=(0.62, 0.45, 0.25, 1)),
    ContainerSpec(name="table", kind="area", x=0.45, y=0.0, half_x=0.2, half_y=0.15, wall=0.0, floor=0.0,
                  rgba=(0.7, 0.7, 0.66, 1)),
)

DEFAULT_CAMERAS = (
    CameraSpec(name="front", pos=(1.45, 0.0, 0.95), target=(0.35, 0.0, 0.12), fovy=50),
    CameraSpec(name="side", pos=(0.45, -1.15, 0.75), target=(0.45, 0.0, 0.05), fovy=55),
)

#: What the default workspace holds and where each starts.
DEFAULT_LAYOUT: tuple[tuple[str, str, str], ...] = (
    ("pillbox", "pillbox", "tray"),
    ("bottle", "bottle", "tray"),
    ("sponge", "sponge", "tray"),
    ("bowl_1", "bowl", "table"),
    ("bowl_2", "bowl", "table"),
    ("cup", "cup", "table"),
    ("book", "book", "table"),
)


# Free space between neighbours so an open finger fits beside an object.
GAP = 0.03
WALL_GAP = 0.015


def _footprint(kind: str) -> float:
    """Radius of the circle an object needs on a surface."""
    g = OBJECT_KINDS[kind]
    if g.shape == "box":
        return math.hypot(g.size[0], g.size[1])
    return g.size[0] + 0.01


def _place_all(rng: random.Random, items: list[tuple[str, str, str]],
               areas: dict[str, tuple[float, float, float, float, bool]]) -> list[ObjectSpec]:
    """Rejection-sample non-overlapping poses inside each support's footprint."""
    placed: list[tuple[str, float, float, float]] = []  # support, x, y, r
    out: dict[str, ObjectSpec] = {}
    # Largest first packs far more reliably; the result keeps the given order.
    for name, kind, support in sorted(items, key=lambda it: -_footprint(it[1])):
        cx, cy, hx, hy, walled = areas[support]
        r = _footprint(kind)
        # Room for a finger between the object and a container wall.
        e = r + (WALL_GAP if walled else 0.0)
        for _ in range(300):
            x = rng.uniform(cx - hx + e, cx + hx - e) if hx > e else cx
            y = rng.uniform(cy - hy + e, cy + hy - e) if hy > e else cy
            if all(s != support or math.hypot(x - px, y - py) > r + pr + GAP for s, px, py, pr in placed):
                break
        else:
            raise ValueError(f"cannot fit {name!r} on {support!r}; use fewer objects or a larger container")
        placed.append((support, x, y, r))
        out[name] = ObjectSpec(name=name, kind=kind, x=round(x, 4), y=round(y, 4),
                               yaw=round(rng.uniform(-math.pi, math.pi), 4), support=support)
    return [out[name] for name, _, _ in items]


def tabletop_scene(seed: Optional[int] = 0, layout: Optional[list[tuple[str, str, str]]] = None) -> TabletopScene:
    """The default workspace with object poses drawn from ``seed`` (None: the
    fixed reference layout, every yaw zero). ``layout`` lists
    ``(name, kind, container)`` to choose other objects."""
    items = list(layout or DEFAULT_LAYOUT)
    areas = {c.name: (c.x, c.y, c.half_x, c.half_y, c.kind != "area") for c in DEFAULT_CONTAINERS}
    rng = random.Random(0 if seed is None else seed)
    for attempt in range(50):
        try:
            objects = _place_all(rng, items, areas)
            break
        except ValueError:
            if attempt == 49:
                raise
    if seed is None:
        objects = [o.model_copy(update={"yaw": 0.0}) for o in objects]
    return TabletopScene(seed=seed, containers=DEFAULT_CONTAINERS, objects=tuple(objects), cameras=DEFAULT_CAMERAS)


# -- home ----------------------------------------------------------------------


class RoomSpec(_Data):
    name: str
    x0: float
    y0: float
    x1: float
    y1: float
    floor_rgba: RGBA = (0.75, 0.7, 0.6, 1)


class FurnitureSpec(_Data):
    """A box-shaped piece of furniture (sofa, counter, table, stand); it blocks
    the base on the map. ``top`` names the surface objects can stand on."""

    name: str
    x: float
    y: float
    half: tuple[float, float, float]
    yaw: float = 0.0
    rgba: RGBA = (0.5, 0.35, 0.2, 1)
    kind: str = "box"


class PlaceSpec(_Data):
    """A named place the base can be sent to: where it stops and which way it faces."""

    name: str
    x: float
    y: float
    theta: float
    room: str


class HomeScene(_Data):
    """A multi-room home: rooms (walls with doorways are derived from them),
    furniture, objects, named places and where the base starts."""

    name: str = "home"
    seed: Optional[int] = None
    rooms: tuple[RoomSpec, ...]
    doors: tuple[tuple[float, float, float, float], ...] = Field(
        description="door openings as wall segments (x0, y0, x1, y1) left open")
    furniture: tuple[FurnitureSpec, ...]
    places: tuple[PlaceSpec, ...]
    objects: tuple[ObjectSpec, ...]
    base_start: str = "living_room"
    wall_height: float = 1.2
    # Where a "block the corridor" perturbation drops its obstacle, by name.
    corridors: dict[str, tuple[float, float]] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _check(self) -> "HomeScene":
        _check_unique("place", [p.name for p in self.places])
        _check_unique("object", [o.name for o in self.objects])
        if self.base_start not in {p.name for p in self.places}:
            raise ValueError(f"base_start {self.base_start!r} is not a place")
        return self

    def place(self, name: str) -> PlaceSpec:
        for p in self.places:
            if p.name == name:
                return p
        raise KeyError(name)

    def furniture_named(self, name: str) -> FurnitureSpec:
        for f in self.furniture:
            if f.name == name:
                return f
        raise KeyError(name)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (min(r.x0 for r in self.rooms), min(r.y0 for r in self.rooms),
                max(r.x1 for r in self.rooms), max(r.y1 for r in self.rooms))


def home_scene(seed: Optional[int] = 0) -> HomeScene:
    """The default home (8 m x 6 m): entrance, living room with sofa and corner
    area, kitchen, manipulation station. The seed jitters object poses."""
    rng = random.Random(0 if seed is None else seed)
    jit = (lambda a: 0.0) if seed is None else (lambda a: rng.uniform(-a, a))
    rooms = (
        RoomSpec(name="entrance", x0=0.0, y0=0.0, x1=2.5, y1=3.5, floor_rgba=(0.55, 0.55, 0.58, 1)),
        RoomSpec(name="living_room", x0=2.5, y0=0.0, x1=8.0, y1=3.5, floor_rgba=(0.72, 0.6, 0.45, 1)),
        RoomSpec(name="kitchen", x0=0.0, y0=3.5, x1=4.0, y1=6.0, floor_rgba=(0.85, 0.85, 0.8, 1)),
        RoomSpec(name="manipulation_station", x0=4.0, y0=3.5, x1=8.0, y1=6.0, floor_rgba=(0.6, 0.68, 0.72, 1)),
    )
    doors = (
        (2.5, 1.0, 2.5, 2.1),  # entrance <-> living room (the only way to the entrance)
        (2.8, 3.5, 3.8, 3.5),  # living room <-> kitchen
        (5.5, 3.5, 6.5, 3.5),  # living room <-> manipulation station
        (0.0, 1.2, 0.0, 2.2),  # front door (closed: drawn as a door panel)
    )
    furniture = (
        FurnitureSpec(name="sofa", x=6.0, y=0.45, half=(0.9, 0.4, 0.22), rgba=(0.35, 0.45, 0.6, 1), kind="sofa"),
        FurnitureSpec(name="coffee_table", x=4.4, y=0.75, half=(0.45, 0.28, 0.2), rgba=(0.45, 0.3, 0.18, 1)),
        FurnitureSpec(name="armchair", x=7.55, y=2.0, half=(0.35, 0.35, 0.22), rgba=(0.35, 0.45, 0.6, 1), kind="sofa"),
        FurnitureSpec(name="plant", x=7.6, y=3.1, half=(0.2, 0.2, 0.45), rgba=(0.2, 0.55, 0.25, 1), kind="plant"),
        FurnitureSpec(name="umbrella_stand", x=0.35, y=0.45, half=(0.13, 0.13, 0.25), rgba=(0.3, 0.3, 0.3, 1),
                      kind="stand"),
        FurnitureSpec(name="shoe_rack", x=0.3, y=3.1, half=(0.25, 0.35, 0.25), rgba=(0.5, 0.36, 0.24, 1)),
        FurnitureSpec(name="kitchen_counter", x=1.5, y=5.65, half=(1.4, 0.3, 0.45), rgba=(0.42, 0.3, 0.22, 1)),
        FurnitureSpec(name="dining_table", x=1.3, y=4.3, half=(0.5, 0.35, 0.37), rgba=(0.55, 0.38, 0.22, 1)),
        FurnitureSpec(name="station_table", x=6.0, y=5.55, half=(0.8, 0.4, 0.37), rgba=(0.5, 0.36, 0.24, 1)),
        FurnitureSpec(name="ur5e_pedestal", x=6.0, y=5.75, half=(0.12, 0.12, 0.3), rgba=(0.2, 0.4, 0.7, 1),
                      kind="robot"),
    )
    places = (
        PlaceSpec(name="entrance", x=1.3, y=1.1, theta=math.pi, room="entrance"),
        PlaceSpec(name="living_room", x=4.2, y=2.2, theta=-0.5, room="living_room"),
        PlaceSpec(name="sofa", x=6.0, y=1.55, theta=-math.pi / 2, room="living_room"),
        PlaceSpec(name="corner_area", x=6.5, y=2.8, theta=0.3, room="living_room"),
        PlaceSpec(name="kitchen", x=2.6, y=4.55, theta=math.pi / 2 + 0.35, room="kitchen"),
        PlaceSpec(name="manipulation_station", x=6.0, y=4.5, theta=math.pi / 2, room="manipulation_station"),
    )
    objects = (
        ObjectSpec(name="umbrella", kind="umbrella", x=0.35, y=0.45, support="umbrella_stand"),
        ObjectSpec(name="remote", kind="remote", x=round(6.0 + jit(0.5), 3), y=round(0.42 + jit(0.08), 3),
                   yaw=round(jit(0.6), 3), support="sofa"),
        ObjectSpec(name="cup", kind="cup", x=round(2.0 + jit(0.3), 3), y=round(5.55 + jit(0.1), 3),
                   support="kitchen_counter"),
        ObjectSpec(name="book", kind="book", x=round(4.4 + jit(0.2), 3), y=round(0.75 + jit(0.1), 3),
                   yaw=round(jit(1.0), 3), support="coffee_table"),
    )
    corridors = {"entrance_door": (2.5, 1.55), "kitchen_door": (3.3, 3.5), "station_door": (6.0, 3.5)}
    return HomeScene(seed=seed, rooms=rooms, doors=doors, furniture=furniture, places=places, objects=objects,
                     corridors=corridors)
