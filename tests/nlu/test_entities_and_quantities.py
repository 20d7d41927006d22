"""Entity linking against a world and numbers in running text."""

from __future__ import annotations

import pytest

from omniact_sdk.nlu.entities import EntityLinker, tokens
from omniact_sdk.nlu.quantities import find_quantities

WORLD = {
    "objects": ["pillbox|pill box", "bowl 1|bowl_1|bowl", "bowl 2|bowl_2|bowl", "cup|mug", "remote|remote control"],
    "containers": ["tray", "basket", "table"],
    "places": ["entrance", "living room|living_room", "sofa", "kitchen"],
    "furniture": ["sofa", "coffee table"],
    "devices": ["living room light", "entrance light", "air conditioner", "reading desk light"],
}


def _found(text: str) -> list[tuple[str, list[str]]]:
    linker = EntityLinker(WORLD)
    return [(m.text, sorted({e.canonical for e in m.entries})) for m in linker.find(tokens(text))]


@pytest.mark.parametrize("text, expected", [
    ("move the cup over to the basket please", [("cup", ["cup"]), ("basket", ["basket"])]),
    ("put my mug on the tray", [("mug", ["cup"]), ("tray", ["tray"])]),          # synonym in the world
    ("is the book on the couch", [("couch", ["sofa"])]),                          # household synonym
    ("turn on the livng room lamp", [("livng room lamp", ["living room light"])]),  # typo and lamp = light
    ("the telly remote", [("telly remote", ["remote"])]),
    ("the hallway light", [("hallway light", ["entrance light"])]),
    ("switch the lounge light off", [("lounge light", ["living room light"])]),
    ("the desk lamp", [("desk lamp", ["reading desk light"])]),
])
def test_mentions(text: str, expected: list[tuple[str, list[str]]]) -> None:
    assert _found(text) == expected


def test_plural_names_every_instance_and_singular_is_ambiguous() -> None:
    linker = EntityLinker(WORLD)
    (bowls,) = linker.find(tokens("both bowls"))
    assert bowls.plural and {e.canonical for e in bowls.entries} == {"bowl 1", "bowl 2"}
    (bowl,) = linker.find(tokens("the bowl"))
    assert not bowl.plural and len({e.canonical for e in bowl.entries}) == 2


def test_ordinals_and_numbers_pick_an_instance() -> None:
    linker = EntityLinker(WORLD)
    assert linker.numbered(tokens("the first bowl")) == ["the", "bowl", "1"]
    assert linker.numbered(tokens("bowl two")) == ["bowl", "2"]
    assert linker.numbered(tokens("the first thing")) == ["the", "first", "thing"]


def test_unknown_things_stay_unknown() -> None:
    assert _found("put the banana in the garage") == []


@pytest.mark.parametrize("text, value, unit", [
    ("set it to seventy five percent", 75, "%"), ("twenty-two degrees", 22, "°C"), ("55°C", 55, "°C"),
    ("at 40 %", 40, "%"), ("lights at half", 50, "%"), ("put the light on full", 100, "%"),
    ("one hundred and twenty", 120, ""), ("2.5 degrees celsius", 2.5, "°C"),
])
def test_quantities(text: str, value: float, unit: str) -> None:
    (q,) = find_quantities(tokens(text))
    assert (q.value, q.unit) == (value, unit)


def test_one_as_a_pronoun_is_no_number() -> None:
    assert find_quantities(tokens("the blue one")) == []


def test_shares_of_the_whole_are_percent() -> None:
    from omniact_sdk.nlu.entities import tokens
    from omniact_sdk.nlu.quantities import find_quantities

    def values(text: str) -> list[tuple[float, str]]:
        return [(q.value, q.unit) for q in find_quantities(tokens(text))]

    assert values("down to about a quarter") == [(25, "%")]
    assert values("three quarters brightness") == [(75, "%")]
    assert values("a third of the way") == [(33, "%")]
    assert values("the third option") == []  # an ordinal, not a share
