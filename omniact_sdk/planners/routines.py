"""Routines: a phrase of the user's own that stands for calls.

People name what they want in their own words and say once what the words
mean: "'movie night' here means movie mode and the living room light at 15 %",
"if I ask for something to fall asleep to, I mean rain sounds", "when I call
you, I'll be in the kitchen". :func:`read_routine` turns such a sentence into a
``routine`` :class:`~omniact_sdk.planners.rules.Rule` (its trigger phrase and
the calls it stands for, read with the planner's own meaning parser), and
:func:`match_routine` finds the routine a later request means.

A routine is a fallback: the planner uses it only for a request it would
otherwise have to ask about, or one it reads only as a look-up while a routine
says to act. So "come to the kitchen" still goes to the kitchen whatever "come
to me" stands for.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING, Any, Callable, Optional, Sequence

from .rules import Rule

if TYPE_CHECKING:
    from .intent.semantic import SemanticParser

__all__ = ["read_routine", "match_routine", "MATCH_SCORE", "SURE_SCORE"]

_QUOTE = "'\"“”‘’"
#: "when I say 'come to me', ...", "if I ever ask for something to fall asleep to, I mean ..."
_WHEN_SAY = re.compile(
    r"^(?:.*?\b)?(?:when(?:ever)?|if|any ?time|every time)\s+(?:i|we|anyone|someone|somebody|they)\s+(?:ever\s+)?"
    r"(?:say|says|ask|asks|call|calls|want|wants|tell you)\b(?:\s+(?:you|for|to|over|me))*\s+"
    r"(?P<trigger>[^,;:]+?)\s*(?:,|;|:|\s[-–—]\s)\s*(?P<body>.+)$", re.I)
#: "'movie night' here means ...", "bath time for the twins means ..."
_MEANS = re.compile(r"^(?:[^:]*:\s*)?[" + _QUOTE + r"]?(?P<trigger>[\w' -]{3,40}?)[" + _QUOTE + r"]?\s+"
                    r"(?:here\s+|always\s+|just\s+|basically\s+|around here\s+)*(?:means|is when|equals)\s+"
                    r"(?P<body>.+)$", re.I)
#: "for sleeping, play white noise"
_FOR_DOING = re.compile(r"^\s*for\s+(?P<trigger>\w+ing(?:\s+\w+)?)\s*,\s*(?P<body>.+)$", re.I)
#: "use rain instead when I'm going to sleep", "set the water heater to 45 when I want a shower"
_BODY_FIRST = re.compile(r"^(?P<body>.+?)\s+(?:when(?:ever)?|if)\s+(?:i|we)(?:'m| am| are)?\s+"
                         r"(?:want|need|ask for|have|going to|go to|take)\s+(?P<trigger>[^,.!]+?)[.!]?$", re.I)
_BODY_FRAME = re.compile(r"^\s*(?:(?:then|so|please|just|that|this|i|that's|it's)\s+)*"
                         r"(?:mean|means|is|will be|want|need|would like|'d like|use)?\s*(?:that\s+)?(?:you\s+)?", re.I)
_CALLED = re.compile(r"\bcalls?\b", re.I)
#: What a summons sounds like, for "when I call you, ...".
SUMMON = "come here, come to me"
#: A body that says where the user is ("I am always sitting on the sofa", "I'll be in the kitchen").
_WHERE_I_AM = re.compile(r"^\s*(?:i|we)(?:'m|'ll be| am| will be| are|'re)\b", re.I)
#: A state said of a thing: "goes into movie mode", "drops to 15%", "goes on forty".
_BECOMES = re.compile(r"\s+(?:goes|go|gets|drops|drop|comes|turns|switches|sits)\s+(?:into|in to|to|on|down to|up to|at)\s+",
                      re.I)
_JOIN = re.compile(r"\s*(?:,|;|\band\b|\bthen\b|\bplus\b)\s*", re.I)
#: What a request must reach against a trigger: its meaning and the trigger's own words together.
MATCH_SCORE = 0.55
#: ... to replace a reading the planner did make (a look-up where the routine acts).
SURE_SCORE = 0.7


def read_routine(sentence: str, parser: "SemanticParser") -> Optional[Rule]:
    """The routine a sentence defines, or None."""
    for pattern in (_MEANS, _WHEN_SAY, _FOR_DOING, _BODY_FIRST):
        m = pattern.match(sentence.strip())
        if not m:
            continue
        trigger = m.group("trigger").strip(_QUOTE + " ,.")
        if _CALLED.search(m.group(0)[:m.start("trigger")]) and trigger.lower() in ("you", "for you", "over"):
            trigger = SUMMON  # "when I call you, ...": the words a user summons the robot with
        said = parser.parse(trigger)
        calls = _calls_of(m.group("body"), parser, said if said is not None and said.matches else None)
        # "X means ..." defines X whatever it reads as; "when I say X, ..." only if X is no request
        # itself ("when I ask you to cool the house, 24 degrees" and "when I ask you to move my pillbox,
        # it goes on the tray" are defaults for those calls).
        if trigger and calls and (pattern is _MEANS or trigger == SUMMON or not _is_call(trigger, calls, parser)):
            skill, params = calls[0]
            return Rule(kind="routine", skill=skill, when={}, values=params, text=sentence, trigger=trigger,
                        calls=tuple((s, tuple(sorted(p.items()))) for s, p in calls))
    return None


def _is_call(text: str, calls: Sequence[tuple[str, dict[str, Any]]], parser: "SemanticParser") -> bool:
    """A trigger that is itself a request ("turn on the light"), or one that names a thing of
    the call the body completes ("move my pillbox" + "it goes on the tray"), defines no new words."""
    parse = parser.parse(text)
    if parse is None or not parse.matches:
        return False
    if not parse.problem:
        return True
    return bool(calls) and parse.skill.name == calls[0][0] and \
        any(v not in (None, "") for v in parse.matches[0].slots.values())


def _calls_of(body: str, parser: "SemanticParser", trigger: Any = None) -> list[tuple[str, dict[str, Any]]]:
    """The calls the body says: each clause read on its own, "it" being what the trigger
    named; a state said of a thing ("the house goes into movie mode") is setting it; a
    body that only says where the user will be ("I'll be in the kitchen") means going there."""
    from ..nlu.entities import tokens

    from .rule_reading import _CONTRAST, _parse_piece

    calls: list[tuple[str, dict[str, Any]]] = []
    previous = trigger
    body = body.split(". ")[0].strip(" .!")
    for clause in ([] if _WHERE_I_AM.match(body) else _JOIN.split(body)):
        if calls and _CONTRAST.match(clause):
            continue  # "..., not the table"
        text = _BODY_FRAME.sub("", clause).strip(" .!")
        if _BECOMES.search(text):
            if text.lower().startswith(("it ", "they ", "them ")):  # "it goes on the tray": where to put it
                text = "put " + _BECOMES.sub(" on ", text, count=1)
            else:
                text = "set " + _BECOMES.sub(" to ", text, count=1)
        if not text:
            continue
        # "the living room light drops to 15%": read loosely, as standing instructions are.
        refers = bool(re.match(r"(?:put )?(?:it|they|them)\b", text, re.I))  # "it" is what the trigger named
        parse = _parse_piece(parser, (text,), previous if refers else None, loose=True)
        if parse is not None and parse.matches and not parse.problem.startswith("missing:"):
            for match in parse.matches:
                calls.append((parse.skill.name, dict(match.slots)))
            previous = parse
    if calls:
        return calls
    places = [e for m in parser.linker.find(tokens(body)) for e in m.entries if e.key in ("places", "furniture")]
    drive = parser.drive_skill()
    if places and drive is not None:
        place = places[0]
        target = place.canonical if place.key == "places" else parser.located.get(place.canonical, "")
        if target:
            return [(drive[0].name, {drive[1]: target})]
    return []


def match_routine(request: str, routines: Sequence[Rule], similar: Callable[[str, str], float], *,
                  at_least: float = MATCH_SCORE) -> Optional[Rule]:
    """The routine ``request`` means, if one scores at least ``at_least``."""
    best: Optional[tuple[float, Rule]] = None
    for rule in routines:
        score = similar(request, rule.trigger) + 0.25 * _shared(request, rule.trigger)
        if score >= at_least and (best is None or score > best[0]):
            best = (score, rule)
    return best[1] if best else None


def _shared(request: str, trigger: str) -> float:
    """The share of the trigger's content words (by stem) the request says."""
    from ..nlu.entities import tokens
    from .intent.semantic import STOPWORDS, _stem

    said = {_stem(t) for t in tokens(request)}
    words = [_stem(t) for t in tokens(trigger) if t not in STOPWORDS]
    return sum(w in said for w in words) / len(words) if words else 0.0


def same_routine(a: Rule, b: Rule, similar: Callable[[str, str], float]) -> bool:
    """Two routines for the same words: the later one replaces the earlier."""
    return similar(a.trigger, b.trigger) + 0.25 * _shared(a.trigger, b.trigger) >= 0.7
