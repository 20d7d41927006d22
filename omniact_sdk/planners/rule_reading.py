"""How a sentence a person said becomes a rule over skill calls (or changes one).

:func:`read_rules` reads standing instructions in the order they were said:

- whether a sentence is a rule at all is memory's durable-statement reader's
  call (one model of meaning for memory and planning), with explicit forms
  ("never ...", "I like ...", "when you ..., ...", "from now on") where it
  hesitates or is missing;
- which call it is about comes from the intent planner's parser, piece by
  piece: a reason or a condition is cut off, framing words go, "it" is what
  the sentence before named;
- when it holds comes from :mod:`omniact_sdk.nlu.times`;
- a later rule replaces, amends ("move the curfew to 11") or lifts ("you can
  ... again", "forget what I said about ...") an earlier one.
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence

from .rules import Rule, _amount, _same

if TYPE_CHECKING:
    from .intent.semantic import SemanticParser

log = logging.getLogger("omniact.planners.rules")

__all__ = ["read_rules"]

_NEGATIVE = re.compile(r"^\s*(?:please\s+|so\s+|and\s+|absolutely\s+|definitely\s+)*(?:never|don't|do not|dont|no|stop|"
                       r"avoid|not)\b\s*(?:ever\s+|you\s+)?", re.I)
_POSITIVE = re.compile(r"^\s*(?:i(?:'d)? (?:like|love|prefer|want)|we (?:like|prefer|want)|always|from now on,?|"
                       r"by default,?|usually|please always)\b\s*", re.I)


_FORBIDS = re.compile(r"\b(?:never|don't|do not|dont|no|not|avoid|mustn't|must not|shouldn't|should not|can't|cannot|"
                      r"isn't allowed|not allowed|off limits|off-limits|forbidden|banned|stays? out|keep out)\b|"
                      r"n't\b", re.I)
# Framing around the request in a standing instruction ("when you put music on for me, ...").
_FRAME = re.compile(r"^\s*(?:(?:please|also|and|so|oh|ok|okay|actually|hey|from now on|by default|in future|"
                    r"whenever|when|if|any time|every time|each time|you can|you may|feel free to|it's fine to|"
                    r"it is fine to|it's ok to|it's okay to|go ahead and|i(?:'d)? (?:like|love|prefer|want)(?: you to)?|"
                    r"we (?:like|prefer|want)|always|usually|whatever you do|you|make sure to|remember to|let's|lets)\b[\s,]*)+",
                    re.I)
# Where a reason or a condition starts: it is not part of what to do.
_REASON = re.compile(r"\s*(?:[,;:]|\s[-–—]\s|\s(?:because|since|as|so that|so|while|when|whenever|if|unless|otherwise|but|cause|"
                     r"cos|'cause|"
                     r"or else)\s)\s*", re.I)
# The same framing inside a piece ("for the AC I always want the fan on low").
_FRAME_INSIDE = re.compile(r"\b(?:i(?:'d)?|we) (?:always |usually |really )?(?:like|love|prefer|want|need)(?: it| you to)?\b|"
                           r"\b(?:i|we|anyone|someone|somebody) (?:ask|asks|tell|tells|say|says) (?:you )?(?:to )?|"
                           r"\b(?:always|usually|for me|for us|please|pls|from now on|by default|in future|absolutely|"
                           r"definitely|really|strictly|ever|at all|under any circumstances|whatever anyone (?:tells|says to) you|"
                           r"normally|generally|typically|use|setting|settings)\b",
                           re.I)
_CONTRAST = re.compile(r"^\s*(?:and\s+|but\s+)?(?:not|never)\s+(?:the|a|an|my|in|on|into|onto|to)\b", re.I)
_REASONING = re.compile(r"^\s*(?:i|we|it|they|he|she|that|this|my|our)\b", re.I)  # a reason, not a ban
_KEEP_OUT = re.compile(r"\b(?:keep|stay|stays|kept)\s+(?:(?:the robot|yourself|it|the base|him|her)\s+)?(?:out of|away from)\s+",
                       re.I)
_KEEP_OFF = re.compile(r"\b(?:leave|keep|stay|stays|remain|remains)\b.{0,30}\boff\b", re.I)
_ABOVE = re.compile(r"\b(?:above|over|more than|higher than|hotter than|warmer than|louder than|brighter than|"
                    r"beyond|exceed|exceeds)\s+(?P<n>[\w.-]+)", re.I)
_BELOW = re.compile(r"\b(?:below|under|less than|lower than|colder than|cooler than|quieter than|dimmer than)\s+"
                    r"(?P<n>[\w.-]+)", re.I)
_OPTION_SLOTS = frozenset({"option_text", "option", "mode"})  # a select's option is the value it sets
_COMPARE = re.compile(r"\b(?:goes|go|gets|get|is|be|set|turned|turn)?\s*(?:above|over|more than|higher than|hotter than|"
                      r"warmer than|louder than|brighter than|beyond|below|under|less than|lower than|colder than|"
                      r"cooler than|quieter than|dimmer than)\b", re.I)


def read_rules(sentences: Iterable[str], parser: "SemanticParser", *, reader: Any = None) -> list[Rule]:
    """Rules from the user's standing instructions, read in the order they were
    said: a later one replaces, amends or lifts an earlier one about the same
    calls ("forget what I said about the music", "make it 50 from now on").
    A sentence that is not a standing instruction (a plain request in the
    history, a remark), or that cannot be read, changes nothing."""
    reader = reader if reader is not None else _reader_for(parser)
    rules: list[Rule] = []
    for said in sentences:
        context = _Context()
        for sentence in _SENTENCES.split(" ".join(str(said).split())):
            if not sentence.strip(" .!"):
                continue
            try:
                rules = _apply(sentence, rules, parser, reader, context)
            except Exception:  # a sentence must never break planning
                log.debug("could not read a rule from %r", sentence, exc_info=True)
    return rules


_SENTENCES = re.compile(r"(?<=[.!?])\s+")


@dataclass
class _Context:
    """What the sentences before said, within one utterance: "that lamp hurts my eyes.
    Whenever you switch it on, half is plenty" -> "it" is the lamp."""

    previous: Any = None


def _reader_for(parser: "SemanticParser") -> Any:
    """The memory's durable-statement reader on the parser's encoder (one model of meaning), or None."""
    encoder = getattr(parser, "encoder", None)
    cached = _READERS.get(id(encoder))
    if cached is not None and cached[0] is encoder:
        return cached[1]
    try:
        from ..memory.durable import DurableReader, is_model

        reader = DurableReader(encoder) if encoder is not None and is_model(encoder) else None
    except ImportError:
        reader = None
    _READERS[id(encoder)] = (encoder, reader)
    return reader


_READERS: dict[int, tuple[Any, Any]] = {}


def similarity(parser: "SemanticParser") -> Any:
    """Cosine similarity of two texts under the parser's encoder (cached per text)."""
    encoder = parser.encoder
    cache: dict[str, Any] = {}

    def vec(text: str) -> Any:
        if text not in cache:
            if len(cache) > 512:  # requests are many over a service's life; triggers few
                cache.clear()
            cache[text] = encoder.encode([text])[0]
        return cache[text]

    return lambda a, b: float(vec(a) @ vec(b))


def _reading(sentence: str, reader: Any) -> str:
    """``rule``, ``revocation`` or ``none`` for one sentence."""
    from ..memory.durable import _EXPLICIT_REVOCATION

    if _EXPLICIT_REVOCATION.search(sentence):
        return "revocation"
    if reader is not None:
        label = reader.read(sentence).label
        if label == "revocation":
            return "revocation"
        if label in ("constraint", "preference", "instruction", "fact"):
            return "rule"  # a fact becomes a rule only if it reads as a call ("the pillbox goes in the basket")
    # Without the model, or where it hesitates: the explicit forms, and a habit
    # ("when you put the heating on, twenty-two is my number").
    if _NEGATIVE.match(sentence) or _POSITIVE.match(sentence) or _HABIT.match(sentence) or \
            _FROM_NOW_ON.search(sentence) or _KEEP_OUT.search(sentence) or _PERMIT.search(sentence):
        return "rule"
    # "Whatever you do, don't put the fan on high": a prohibition after a comma, unless it is for now.
    if not _MOMENTARY.search(sentence) and any(_NEGATIVE.match(p) for p in re.split(r"[,;:]\s*", sentence)[1:]):
        return "rule"
    return "none"


_FROM_NOW_ON = re.compile(r"\b(?:from now on|from today on|going forward|in future|in the future|every single time|"
                          r"each and every time)\b", re.I)
# "Desk light's good to use", "the kitchen is fine to visit again": a permission (it lifts a ban).
_PERMIT = re.compile(r"\b(?:good|fine|ok|okay|safe|allowed|free) to (?:use|go|visit|turn on|switch on|play|run)\b|"
                     r"\b(?:is|are|'s) (?:fine|ok|okay|good) (?:now|again)\b", re.I)
_MOMENTARY = re.compile(r"\b(?:yet|right now|for now|at the moment|just now|this time|for a bit|for a minute|today|"
                        r"tonight)\b", re.I)
_HABIT = re.compile(r"^\s*(?:(?:ok|okay|oh|and|so|also|please)[, ]+)*(?:whenever|when|if|every time|any ?time|each time)\s+"
                    r"(?:i|you|we|anyone|someone|somebody|u)\b", re.I)


@dataclass
class _Said:
    skill: str
    slots: dict[str, Any]
    negative: bool
    added: set[str] = field(default_factory=set)  # slots a later piece gave: what the rule sets


def _read_calls(text: str, parser: "SemanticParser", context: Optional[_Context] = None) -> Optional[_Said]:
    """The call a standing instruction is about, from its pieces ("when you put
    music on for me" + "keep it at volume 25"), with whether it is forbidden.
    Slots a later piece adds ("..., it goes on the tray") are what the rule sets.
    Pieces are read strictly first; only if none reads, loosely."""
    said = _read_pieces(text, parser, context, loose=False)
    if said is None:
        said = _read_pieces(text, parser, context, loose=True)
    return said


def _read_pieces(text: str, parser: "SemanticParser", context: Optional[_Context], *, loose: bool) -> Optional[_Said]:
    from ..nlu.entities import tokens
    from ..nlu.quantities import find_quantities

    pieces = [p for p in _REASON.split(text) if p and p.strip(" ,.")]
    said: Optional[_Said] = None
    pending_negative = False
    previous = context.previous if context is not None else None
    for k, piece in enumerate(pieces):
        if k > 0 and _CONTRAST.match(piece):
            continue  # "it goes on the tray, not the table": the contrast is no rule of its own
        if _KEEP_OUT.search(piece):  # "keep the robot out of the kitchen": do not go there
            piece = "never go to " + piece[_KEEP_OUT.search(piece).end():]
        negative = bool(_FORBIDS.search(piece))
        kept_off = bool(_KEEP_OFF.search(piece))
        body = _NEGATIVE.sub("", piece) if _NEGATIVE.match(piece) else piece
        body = _FRAME.sub("", body).strip(" ,.!")
        if not body:
            continue
        inside = " ".join(_FRAME_INSIDE.sub(" ", body).split())
        bare = " ".join(_COMPARE.sub(" ", _FORBIDS.sub(" ", inside)).split())  # "never goes above fifty" -> "fifty"
        allowed = " ".join(_PERMIT.sub(" ", inside).split())  # "desk light's good to use" -> "desk light's"
        parse = _parse_piece(parser, (body, _FORBIDS.sub(" ", body).strip(), inside, bare, allowed), previous, loose)
        if parse is None:
            if said is not None:
                _newer_amount(said, body, parser)  # a reason ("I don't want to bother them") sets no polarity
            elif negative and not _REASONING.match(piece):
                pending_negative = True  # "Never, ever, ..." before the call
            elif context is not None and not loose:
                partial = parser.parse(inside or body, previous=previous)
                if partial is not None and partial.matches and partial.problem.startswith("unknown:") and \
                        _names_world(partial, parser):
                    context.previous = partial  # "the entrance light shines into ...": names the light for "it"
            continue
        slots = dict(parse.matches[0].slots)
        if kept_off and not negative:
            on = _switched_on(parse.skill.name, parser)
            if on is not None:  # "leave it off after eleven": a ban on switching it on
                slots[on[0]], negative = on[1], True
        if said is not None and parse.skill.name != said.skill and len(find_quantities(tokens(body))) == 1 \
                and len([t for t in tokens(body) if t.isalpha()]) <= 3:
            _newer_amount(said, body, parser)  # "..., twenty-one is enough": an amount, whatever else it resembles
            continue
        if said is None:
            said = _Said(parse.skill.name, slots, negative or pending_negative)
        elif parse.skill.name == said.skill:
            for name, v in slots.items():
                if name not in said.slots or said.slots[name] != v:
                    said.added.add(name)
                said.slots[name] = v  # a later piece says more (or a newer value) of the same call
            said.negative = said.negative or negative
        previous = parse
        if context is not None:
            context.previous = parse
    return said


def _parse_piece(parser: "SemanticParser", attempts: Sequence[str], previous: Any, loose: bool) -> Any:
    """The first clean parse of the attempts; else one that only leaves a few words
    unread or a value open ("we normally run the water heater at forty-five")."""
    from ..nlu.entities import tokens

    found = None
    for attempt in dict.fromkeys(a for a in attempts if a):
        candidate = parser.parse(attempt, previous=previous)
        if candidate is None or len(candidate.matches) != 1:
            continue
        if not candidate.problem:
            return candidate
        problem = candidate.problem
        if loose and found is None and _names_world(candidate, parser) and (problem.startswith("missing:") or (
                problem.startswith("unknown:") and len(tokens(problem.split(":", 1)[1])) <= 2)):
            found = candidate
    return found


def _names_world(parse: Any, parser: "SemanticParser") -> bool:
    """A partial reading counts only if it names a thing of the world (a device, an object, a place)."""
    fields = parser.fields[parse.skill.name]
    return any(fields[n].vocabulary for m in parse.matches for n in m.slots if n in fields)


def _switched_on(skill: str, parser: "SemanticParser") -> Optional[tuple[str, Any]]:
    """The enum value that switches a skill's device on ("on", "play"), if it has one."""
    for name, spec in parser.fields[skill].items():
        if spec.kind == "enum":
            for value in ("on", "play"):
                if value in spec.enum:
                    return name, value
    return None


def _newer_amount(said: _Said, piece: str, parser: "SemanticParser") -> None:
    """A piece that only gives a number ("..., I prefer 40") sets the amount the call has."""
    from ..nlu.entities import tokens
    from ..nlu.quantities import find_quantities

    found = find_quantities(tokens(piece))
    fields = parser.fields[said.skill]
    amounts = [n for n in said.slots if fields.get(n) is not None and fields[n].kind in ("integer", "number")]
    if not amounts:  # "when I ask you to cool the house, twenty-four degrees": the one field it fits
        amounts = [n for n, f in fields.items() if f.kind in ("integer", "number") and
                   (f.minimum is None or found and found[0].value >= f.minimum) and
                   (f.maximum is None or found and found[0].value <= f.maximum)]
    if len(found) == 1 and len(amounts) == 1:
        value = found[0].value
        said.slots[amounts[0]] = int(value) if fields[amounts[0]].kind == "integer" else value


def _rule_of(said: _Said, sentence: str, window: "Any", parser: "SemanticParser") -> Optional[Rule]:
    fields = parser.fields[said.skill]
    when: dict[str, Any] = {}
    values: dict[str, Any] = {}
    for name, value in said.slots.items():
        spec = fields.get(name)
        if spec is None:
            continue
        if said.negative:
            if spec.kind not in ("integer", "number"):  # a ban names what; a level is not part of it
                when[name] = value
        elif (spec.vocabulary or spec.kind == "text") and name not in _OPTION_SLOTS and name not in said.added:
            when[name] = value  # what the preference is about: the device, the kind of audio
        elif not (spec.kind == "enum" and (spec.required or name == "action")):  # the verb says which calls
            values[name] = value
    drops: tuple[str, ...] = ()
    if said.negative and any(n != "action" and fields.get(n) is not None and fields[n].kind == "enum" for n in when):
        # "don't put the fan on high": the ban is on the fan speed, whatever the verb ("cool", "on");
        # a call with it runs without it.
        when.pop("action", None)
        drops = tuple(n for n in when if fields[n].kind == "enum" and not fields[n].required)
    if said.negative:
        limits = _limits_of(window.rest, said, fields)
        for name in limits:
            when.pop(name, None)
        return Rule("forbid", said.skill, when, {}, sentence.strip(), window.after, window.before, limits, drops)
    if not values:
        return Rule("permit", said.skill, when, {}, sentence.strip(), window.after, window.before)
    return Rule("default", said.skill, when, values, sentence.strip(), window.after, window.before)


def _limits_of(text: str, said: _Said, fields: Mapping[str, Any]) -> dict[str, tuple[str, float]]:
    """ "Never above fifty": the amount the call names becomes a limit, not a value."""
    from ..nlu.entities import tokens
    from ..nlu.quantities import find_quantities

    out: dict[str, tuple[str, float]] = {}
    for op, pattern in ((">", _ABOVE), ("<", _BELOW)):
        m = pattern.search(text)
        if m is None:
            continue
        found = find_quantities(tokens(text[m.start("n"):]))
        if not found or found[0].start != 0:
            continue
        limit = found[0].value
        name = next((n for n, v in said.slots.items() if _amount(v) == limit), None)
        if name is None:  # "never to go above 50": the one amount or option the skill sets
            amounts = [n for n, f in fields.items() if f.kind in ("integer", "number") or n in _OPTION_SLOTS]
            name = amounts[0] if len(amounts) == 1 else None
        if name is not None:
            out[name] = (op, limit)
    return out


def _compatible(old: Rule, skill: str, slots: Mapping[str, Any]) -> bool:
    """``old`` is about these calls: same skill, and no name in common differs."""
    return old.skill == skill and all(_same(slots[k], v) for k, v in old.when.items() if k in slots)


def _apply(sentence: str, rules: list[Rule], parser: "SemanticParser", reader: Any,
           context: Optional[_Context] = None) -> list[Rule]:
    from ..nlu.times import find_window

    from ..memory.meaning import has_change_word

    from .routines import read_routine, same_routine

    routine = read_routine(sentence, parser)
    if routine is not None:  # "'movie night' means ...": the newest routine for the same words stands
        similar = similarity(parser)
        return [r for r in rules if not (r.kind == "routine" and same_routine(r, routine, similar))] + [routine]
    reading = _reading(sentence, reader)
    window = find_window(sentence.strip())
    if reading == "none" and not (rules and has_change_word(sentence)):
        if context is not None:
            _read_calls(window.rest, parser, context)  # what it names, for "it" in the next sentence
        return rules
    if window.after is None and window.before is None and has_change_word(sentence):
        moved = _moved_window(sentence, rules, parser)
        if moved is not None:
            return moved
    said = _read_calls(window.rest, parser, context)
    if said is None and has_change_word(sentence):
        changed = _new_amount(sentence, rules, parser)  # "actually, make that 60"
        if changed is not None:
            return changed
    if reading == "none":
        # "Volume 25 is too quiet now, I prefer 40": a change said of calls a rule is about amends it.
        if said is None or not any(_compatible(r, said.skill, said.slots) for r in rules):
            return rules
    if reading == "revocation":
        if said is not None:
            kept = [r for r in rules if not _compatible(r, said.skill, said.slots)]
            if len(kept) < len(rules):
                return kept
        return _retire_closest(sentence, rules, parser)
    if said is None:
        return rules
    rule = _rule_of(said, sentence, window, parser)
    if rule is None:
        return rules
    if rule.kind == "permit":
        # "you can put the book in the basket now": lifts a ban on what it names (whatever verb it
        # reads); it adds no rule.
        names = {k: v for k, v in said.slots.items() if k != "action"}
        return [r for r in rules if not (r.kind == "forbid" and _compatible(r, rule.skill, names))]
    # A newer rule of the same kind about the same calls replaces the older one.
    kept = [r for r in rules if not (r.kind == rule.kind and _compatible(r, rule.skill, rule.when) and
                                     _compatible(rule, r.skill, r.when) and
                                     (rule.kind == "forbid" or set(r.values) & set(rule.values)))]
    return kept + [rule]


_MOVED_TO = re.compile(r"\b(?:to|at|until|till|from)\s+(\d{1,2})(?::(\d{2}))?\s*(am|pm|a\.m\.|p\.m\.)?", re.I)


def _moved_window(sentence: str, rules: list[Rule], parser: "SemanticParser") -> Optional[list[Rule]]:
    """ "Move the music curfew to 11 pm instead of 10": the closest rule with a time
    of day gets the new time; None when nothing like that is said."""
    from dataclasses import replace

    from ..memory.meaning import CHANGED, cosine

    m = _MOVED_TO.search(sentence)
    timed = [i for i, r in enumerate(rules) if r.after is not None or r.before is not None]
    encoder = getattr(parser, "encoder", None)
    if m is None or not timed or encoder is None:
        return None
    hour, minute = int(m.group(1)), int(m.group(2) or 0)
    suffix = (m.group(3) or "").lower()
    if suffix.startswith("p") and hour < 12:
        hour += 12
    if hour > 23 or minute > 59:
        return None
    vecs = encoder.encode([sentence] + [rules[i].text for i in timed])
    scores = [cosine(vecs[0], v) for v in vecs[1:]]
    k = max(range(len(timed)), key=lambda j: scores[j])
    if scores[k] < CHANGED:
        return None
    old = rules[timed[k]]
    if not suffix and old.after is not None and old.after >= 12 * 60 and hour < 12:
        hour += 12  # "to 11" said of an evening curfew
    minutes = hour * 60 + minute
    new = replace(old, after=minutes, text=f"{old.text} ({sentence.strip()})") if old.after is not None else \
        replace(old, before=minutes, text=f"{old.text} ({sentence.strip()})")
    return rules[:timed[k]] + [new] + rules[timed[k] + 1:]


def _new_amount(sentence: str, rules: list[Rule], parser: "SemanticParser") -> Optional[list[Rule]]:
    """A change that names only a new amount ("actually, make that 60 - thirty is too
    dim") sets it in the closest default with one amount; None when there is none."""
    from dataclasses import replace

    from ..memory.meaning import REVOKES, cosine
    from ..nlu.entities import tokens
    from ..nlu.quantities import find_quantities

    said = [q.value for q in find_quantities(tokens(sentence))]
    candidates = [i for i, r in enumerate(rules) if r.kind == "default" and len(r.values) == 1 and
                  _amount(next(iter(r.values.values()))) is not None]
    encoder = getattr(parser, "encoder", None)
    if not said or not candidates or encoder is None:
        return None
    vecs = encoder.encode([sentence] + [rules[i].text for i in candidates])
    # Naming the old amount ("thirty is far too dim") says which rule changes.
    scores = [cosine(vecs[0], v) + (0.3 if _amount(next(iter(rules[i].values.values()))) in said else 0.0)
              for v, i in zip(vecs[1:], candidates)]
    k = max(range(len(candidates)), key=lambda j: scores[j])
    if scores[k] < REVOKES:
        return None
    old = rules[candidates[k]]
    (name, value), = old.values.items()
    new = next((v for v in said if v != _amount(value)), None)
    if new is None:
        return None
    if isinstance(value, str):
        fresh: Any = re.sub(r"-?\d+(?:[.,]\d+)?", str(int(new) if float(new).is_integer() else new), value, count=1)
    else:
        fresh = int(new) if isinstance(value, int) and float(new).is_integer() else new
    rule = replace(old, values={name: fresh}, text=f"{old.text} ({sentence.strip()})")
    return rules[:candidates[k]] + rules[candidates[k] + 1:] + [rule]


def _retire_closest(sentence: str, rules: list[Rule], parser: "SemanticParser") -> list[Rule]:
    """A revocation that names no call ("ignore my light preference from before")
    retires the rule closest to it in meaning, if any is close enough."""
    from ..memory.meaning import REVOKES, cosine, revocation_subject

    encoder = getattr(parser, "encoder", None)
    if not rules or encoder is None:
        return rules
    vecs = encoder.encode([revocation_subject(sentence)] + [r.text for r in rules])
    scores = [cosine(vecs[0], v) for v in vecs[1:]]
    best = max(range(len(rules)), key=lambda i: scores[i])
    if scores[best] < REVOKES:
        return rules
    return rules[:best] + rules[best + 1:]


