"""Request-level understanding around the clause parsers: order words
("before you X, Y"), clauses that only the meaning parser covers, pronouns
across clauses, statements that are context rather than requests, a look that
needs the base to drive there first, and the question to ask when a clause
cannot be turned into a call."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence, Union

from ...actions import ActionType
from ...nlu.entities import tokens
from .clauses import Atom, join_atoms
from .matcher import ClauseMatch, IntentMatcher, Unmatched
from .semantic import ClauseParse, SemanticParser

if TYPE_CHECKING:
    from ...skills import Skill

_BEFORE = re.compile(r"^\s*before (?:you |we |i )?(?P<x>[^,]+?),\s*(?P<y>.+)$", re.I | re.S)
_AFTER = re.compile(r"^\s*(?:after|once|when) (?:you(?:'ve| have)? |we(?:'ve)? |it's |you're )?(?:done |finished )?"
                    r"(?P<x>[^,]+?),\s*(?:then\s+)?(?P<y>.+)$", re.I | re.S)
_Y_AFTER_X = re.compile(r"^(?P<y>.+?),?\s+(?:but )?(?:only )?after (?!that\b|this\b|which\b|it\b)(?:you |that you )?"
                        r"(?P<x>[^,]+)$", re.I | re.S)
_Y_BEFORE_X = re.compile(r"^(?P<y>.+?),?\s+but (?:first|before that)\s*,?\s*(?P<x>.+)$", re.I | re.S)
#: A statement about the situation, not a request ("I'm expecting a delivery").
_STATEMENT = re.compile(r"^(?!i want|i need|i'd like|i would like|we need|we want)"
                        r"(?:i'm|i am|we're|we are|i've|we've|i have|we have|i just|i \w+ed\b|my \w+(?:'s|'re| is| are)(?:n't)?|"
                        r"my \w+ (?:isn't|aren't|was|were|wasn't|weren't|has|have|hasn't|haven't)|"
                        r"the \w+(?: \w+)?(?:'s| is| are)|it's|it is|that's|there's|she's|he's|they're|i think|i guess|"
                        r"looks like|seems|(?:someone|somebody|everyone|everybody|nobody|no one)(?:'s| is| has)|"
                        r"just (?:got|came|finished|woke|arrived)|can't \w+|cannot \w+|"
                        r"(?:phew|whew|ugh|hmm+|wow|ah+|oops|yay|lol|omg|gosh|jeez|brr+|sigh|argh|meh|yikes)$)\b")
_INTERJECTION = re.compile(r"^(?:(?:phew|whew|ugh|hmm+|wow|ah+|oh|oops|gosh|jeez|brr+|sigh|argh|meh|yikes|man|"
                           r"honestly|well)\b[\s,!.]*)+")


#: Words that open a clause without being its content ("so", "ok so", "by the way").
_DISCOURSE = re.compile(r"^(?:(?:so|ok|okay|well|oh|and|but|anyway|anyhow|look|listen|honestly|btw|by the way|"
                        r"um+|uh+|right|alright|see|now|also|plus|you know)\b[\s,!.]*)+")
#: A narrative clause: a subject, then a finite verb that is no request ("my son lives in Sydney",
#: "so my daughter called this morning", "I keep forgetting things", "the game starts at eight").
# A verb in the past: regular ("called", "turned"; not "need", "bed", "red") or one of the common irregular ones
# that cannot be read as an imperative ("put", "set", "let" can).
_ED = (r"(?:\w{3,}[^e\W]ed|bought|brought|took|made|found|lost|forgot|gave|ran|sat|slept|spent|thought|told|wrote|"
       r"ate|drank|fell|broke|paid|sent|met|heard|saw|came|went|got|left|said|kept|felt|knew|began|became|caught|"
       r"chose|drove|flew|grew|held|lent|meant|rode|rang|sold|stood|taught|threw|woke|wore|won|did|had)")
_PAST_OR_AUX = (r"(?:" + _ED + r"|was|were|is|are|has|have|had|does|did|doesn't|didn't|isn't|aren't|wasn't|"
                r"weren't|won't|will|would(?! you)|can't|couldn't|should|got|gets|came|comes|went|goes|left|said|"
                r"says|told|tells|lives|works|starts|keeps|thinks|likes|loves|hates|seems|looks|feels|knows|wants|"
                r"needs)")
_NARRATIVE = re.compile(
    r"^(?:(?:my|our|his|her|their) (?:\w+ ){0,2}?\w+'s (?:way|too|so|really|very|a bit|kind of|pretty|super|"
    r"far|not|still|already|gone|broken|dead)\b"  # "my reading lamp's way too harsh"
    r"|(?:my|our|his|her|their) (?:\w+ ){0,2}?" + _PAST_OR_AUX +
    r"|(?:he|she|they|it|this|that|someone|somebody) " + _PAST_OR_AUX +
    r"|the (?:\w+ ){1,5}?(?:is|are|isn't|aren't|keeps|seems|looks|sounds|feels) "  # "the fan on the AC is loud"
    r"|the (?:\w+ ){0,2}?(?:" + _ED + r"|was|were|has|had|did|didn't|wasn't|weren't|starts|begins|ends|opens|"
    r"closes)"
    # "I" or "we" and any verb that does not ask for something ("I always forget half of it", "we can
    # never remember"): a request says want, need, would like, wonder, hope, or starts with the verb.
    r"|(?:i|we) (?:(?:always|never|usually|often|sometimes|really|still|just|also|can|could|do|did|will|"
    r"can never|could never|don't|didn't) )?"
    r"(?!want|need|would|'d|wish|wonder|hope|must|should|ought|could|might|may|have to|has to|gotta|wanna|"
    r"can't see|cannot see|forgot to|"
    r"(?:was|am|were) (?:wondering|hoping)|(?:think|thought|guess) (?:you|u) (?:could|can)|like you|"
    r"(?:'d|would) like|please|mean)[a-z']+)\b")
#: Addressing someone, and nothing else ("young man", "my dear").
_ADDRESS = re.compile(r"^(?:young man|young lady|(?:my )?dear|darling|sweetie|sweetheart|mate|pal|buddy|"
                      r"my friend|sir|ma'am|madam|love)$")


#: Asking to act on what was just said, and nothing more ("sort that out", "can you fix it?").
_DO_IT = re.compile(r"^(?:(?:can|could|would|will) you |please )?(?:sort (?:that|it|this) out|sort out (?:that|it|this)|"
                    r"fix (?:that|it|this)|deal with (?:that|it|this)|handle (?:that|it|this)|"
                    r"take care of (?:that|it|this)|do something about (?:that|it|this))(?: for me| please)?$")


def _bare(text: str) -> str:
    """The clause without its opening interjections and discourse words, lower case."""
    return _DISCOURSE.sub("", _INTERJECTION.sub("", text.strip(" -–—").lower())).strip(" ,.!?")


def _acts_on_the_remark(text: str) -> bool:
    """ "Sort that out", "can you fix it?": a request for what the remark before it says."""
    return bool(_DO_IT.match(_bare(text)))


def is_statement(text: str) -> bool:
    """A remark about the situation ("ugh, the light's way too harsh"), not a request."""
    t = text.strip(" -–—").lower()
    bare = _bare(text)
    return bool(_STATEMENT.match(t) or _STATEMENT.match(_INTERJECTION.sub("", t)) or _STATEMENT.match(bare)
                or _NARRATIVE.match(bare) or _ADDRESS.match(bare))


_FIRST_OF_ALL = re.compile(r"^\s*(?:before anything else|first of all|first things first|first off)\s*,?\s*", re.I)


def reorder(request: str) -> str:
    """Clauses in the order to do them: "before you X, Y" -> "Y, then X"."""
    request = re.sub(r"(?<=\w):\s+", ", ", request)  # "off to bed: light off, sleep mode" lists clauses
    request = _FIRST_OF_ALL.sub("", request)  # "before anything else X, then Y" is in order already
    pieces = re.split(r"(?<=[.!?])\s+", request.strip())
    out = []
    for piece in pieces:
        m = _BEFORE.match(piece)
        if m:
            out.append(f"{m.group('y').rstrip('.!? ')}, then {m.group('x')}.")
            continue
        m = _AFTER.match(piece)
        if m and len(m.group("x").split()) >= 2:
            out.append(f"{m.group('x')}, then {m.group('y')}")
            continue
        m = _Y_AFTER_X.match(piece)
        if m and len(m.group("x").split()) >= 2:
            out.append(f"{m.group('x')}, then {m.group('y')}")
            continue
        m = _Y_BEFORE_X.match(piece)
        if m:
            out.append(f"{m.group('x')}, then {m.group('y')}")
            continue
        out.append(piece)
    return " ".join(out)


@dataclass
class Understood:
    """A clause turned into matches (one per instance), or a question about it."""

    text: str
    matches: list[ClauseMatch] = field(default_factory=list)
    question: str = ""
    report: bool = False
    context_only: bool = False
    requested: bool = False  # a remark the speaker then asked to act on ("it's too dark. Sort that out")


def understand(segments: Sequence[Union[ClauseMatch, Unmatched]], atoms_of: Mapping[int, list[Atom]],
               matcher: IntentMatcher, semantic: Optional[SemanticParser]) -> list[Understood]:
    """Template matches pass through; runs of unmatched atoms go to the meaning parser."""
    out: list[Understood] = []
    previous: Optional[ClauseParse] = None
    last_objects: list[str] = []
    i = 0
    while i < len(segments):
        seg = segments[i]
        if isinstance(seg, ClauseMatch) and seg.wildcards and not seg.is_report and semantic is not None:
            # A template wildcard swallows whatever follows ("play {audio_type}" takes "podcast at 35 and
            # dim the lamp"); the schema-aware parse decides instead when it understands the clause.
            alt = semantic.parse(seg.text, previous=previous, last_objects=last_objects)
            plausible = semantic.plausible_wildcards(seg)
            if alt is not None and not alt.problem and (not plausible or (
                    alt.matches[0].skill is seg.skill and not set(seg.slots) - set(alt.matches[0].slots) - {"device"})):
                # The same skill with at least the template's values, or a template reading that does not
                # hold ("turn the light {color}" of "turn the light on at 60"): take the schema-aware reading.
                for m in alt.matches:
                    m.text = seg.text
                out.append(Understood(seg.text, matches=alt.matches))
                last_objects = _objects_of(alt.matches) or last_objects
                previous = alt
                i += 1
                continue
            if not plausible or (alt is not None and alt.skill is seg.skill and
                                 alt.problem.startswith(("option:", "ambiguous:"))):
                joined = atoms_of.get(i, [])
                if len(joined) > 1 and not plausible:
                    # "turn off the {audio_type}" swallowed "living room light and put on some rain
                    # sounds": read the clauses it joined on their own instead.
                    parsed = _parse_run(joined, matcher, semantic, previous, last_objects)
                    if all(u.matches or u.context_only for u in parsed):
                        out.extend(parsed)
                        previous, last_objects = _last_reading(parsed, previous, last_objects)
                        i += 1
                        continue
                out.append(_question(seg.text, alt, matcher, semantic))
                i += 1
                continue
        if isinstance(seg, ClauseMatch) and semantic is not None and not seg.is_report:
            which = semantic.ambiguous_names(seg)
            if which:  # a template slot said "the bowl" and the world has two
                out.append(Understood(seg.text, question=f"In \"{seg.text}\", which {which[0]} do you mean: "
                                                          f"{', '.join(which[1])}?"))
                i += 1
                continue
        if isinstance(seg, ClauseMatch):
            if seg.is_report:
                out.append(Understood(seg.text, report=True))
            else:
                out.append(Understood(seg.text, matches=[seg]))
                last_objects = _objects_of([seg]) or last_objects
                previous = ClauseParse(skill=seg.skill, score=1.0, matches=[seg])  # type: ignore[arg-type]
            i += 1
            continue
        run: list[Atom] = []
        while i < len(segments) and isinstance(segments[i], Unmatched):
            run.extend(atoms_of.get(i, [Atom(segments[i].text)]))
            i += 1
        # Atoms of function words only ("go", "thank you", "so um") carry no request of their own,
        # unless the run is nothing else.
        said = {a.text: _has_content(a.text) or _acts_on_the_remark(a.text)
                or _sure_request(a.text, semantic, previous) for a in run}
        if any(said.values()):
            run = [a for a in run if said[a.text]] if all(
                said[a.text] or not _joins(a.text) for a in run) else run
        if not run or (not any(said[a.text] for a in run) and len(segments) > 1):
            continue
        if semantic is None:
            out.extend(Understood(a.text, question=matcher.question_for(a.text)) for a in run)
            continue
        out.extend(_parse_run(run, matcher, semantic, previous, last_objects))
        previous, last_objects = _last_reading(out, previous, last_objects)
    # "It's too dark in here. Sort that out": the request is the remark's own reading.
    for k, u in enumerate(out):
        if k and _acts_on_the_remark(u.text):
            said = next((r for r in reversed(out[:k]) if r.matches or r.question), None)
            if said is not None and said.matches and is_statement(said.text):
                said.requested = True
                u.matches, u.question, u.context_only = [], "", True
    # Statements that set the scene ("I'm expecting a delivery") are context, when
    # something else in the request is a request.
    acted = any(u.matches for u in out)
    for u in out:
        if u.question and acted and is_statement(u.text):
            u.question, u.context_only = "", True
    _refer_back(out)
    # "make the AC colder, 19 degrees": a clause of numbers only says more of the call before it.
    for a, b in zip(out, out[1:]):
        if len(a.matches) == 1 and len(b.matches) == 1 and a.matches[0].skill is b.matches[0].skill and \
                _numbers_only(b.text) and all(b.matches[0].slots.get(k) == v for k, v in a.matches[0].slots.items()):
            a.matches, a.context_only = [], True
    # "It's way too quiet in here. Some music maybe?": the remark gives the reason, the
    # request says what to do; the remark's own reading of the same skill is dropped.
    # "the bottle is already on your tray, carry it to the kitchen": a remark that reads as
    # an action says how things are; with a request beside it, it is not done again.
    asked_for = {m.skill.name for u in out if u.matches and not is_statement(u.text) for m in u.matches
                 if m.skill is not None}
    for u in out:
        if u.matches and is_statement(u.text) and not u.requested and any(
                m.skill is not None and (m.skill.name in asked_for or (asked_for and _acts(m.skill)))
                for m in u.matches):
            _where_it_is(u.matches, [m for r in out if r is not u and not is_statement(r.text) for m in r.matches])
            u.matches, u.context_only = [], True
    return out


def _where_it_is(remarks: Sequence[ClauseMatch], requests: Sequence[ClauseMatch]) -> None:
    """"the book is in the basket, move it to the table": the remark says where the book
    is; the request that moves the same thing and names no source takes it from there."""
    for said in remarks:
        if said.skill is None or "target" not in said.slots:
            continue
        for m in requests:
            if m.skill is not said.skill or "source" in m.slots or "source" not in _params(m.skill):
                continue
            same = [k for k in ("item_name", "item", "object") if k in said.slots and said.slots.get(k) == m.slots.get(k)]
            if same and said.slots["target"] != m.slots.get("target"):
                m.slots["source"] = said.slots["target"]
                m.slot_text["source"] = said.slot_text.get("target", str(said.slots["target"]))


def _params(skill: Any) -> set[str]:
    params = getattr(skill, "Params", None)
    return set(getattr(params, "model_fields", {}) or {})


def _acts(skill: Any) -> bool:
    """A skill that changes the world (a look-up or a report does not)."""
    from .report import is_informational

    return not is_informational(skill) and getattr(skill, "action_type", None) is not ActionType.TALK


def _last_reading(done: Sequence[Understood], previous: Optional[ClauseParse],
                  last_objects: list[str]) -> tuple[Optional[ClauseParse], list[str]]:
    """What the next clause's pronouns and ellipses refer to: the last clause understood."""
    for u in reversed(done):
        if u.matches:
            skill = u.matches[0].skill
            return (ClauseParse(skill=skill, score=1.0, matches=u.matches),  # type: ignore[arg-type]
                    _objects_of(u.matches) or last_objects)
    return previous, last_objects


_TEXT_PRONOUNS = frozenset({"it", "that", "this", "them", "those", "these"})


def _refer_back(out: Sequence[Understood]) -> None:
    """A free-text value that is only a pronoun ("find *it* on the map", "remember *that*")
    is what the clause before was about: its free text, else the object it named."""
    from .semantic import OPEN_TEXT

    earlier, said_by = "", ""
    for u in out:
        for m in list(u.matches):
            skill = m.skill.name if m.skill is not None else ""
            for slot in m.wildcards:
                value = str(m.slots.get(slot, "")).strip()
                if value in _TEXT_PRONOUNS and slot in OPEN_TEXT:
                    if not earlier:
                        u.matches, u.question = [], f"In \"{u.text}\", what does \"{value}\" refer to?"
                    elif said_by == skill:  # "..., remember that.": the call before already does it
                        u.matches, u.context_only = [], True
                    else:
                        m.slots[slot] = earlier
                elif slot in OPEN_TEXT and value:
                    earlier, said_by = value, skill
            objects = _objects_of([m])
            if objects and not any(s in OPEN_TEXT for s in m.wildcards):
                earlier, said_by = objects[0], skill


def _numbers_only(text: str) -> bool:
    from ...nlu.quantities import find_quantities

    toks = tokens(text)
    inside = {i for q in find_quantities(toks) for i in range(q.start, q.end)}
    return bool(inside) and all(i in inside or not _has_content(t) for i, t in enumerate(toks))


def _has_content(text: str) -> bool:
    from ...nlu.lexicon import FILLERS
    from .semantic import STOPWORDS

    return any(t not in STOPWORDS and t not in FILLERS for t in tokens(text))


def _sure_request(text: str, semantic: Optional[SemanticParser], previous: Optional[ClauseParse]) -> bool:
    """Function words only, yet unmistakably a request ("also, what time is it there?")."""
    if semantic is None:
        return False
    parse = semantic.parse(text, previous=previous)
    return parse is not None and not parse.problem and parse.score >= semantic.sure


def _joins(text: str) -> bool:
    """A lone motion verb ("go", "come") belongs to the clause after it."""
    return tokens(text) in (["go"], ["come"], ["go", "and"])


def _parse_run(run: Sequence[Atom], matcher: IntentMatcher, semantic: SemanticParser,
               previous: Optional[ClauseParse], last_objects: list[str]) -> list[Understood]:
    """Group the atoms of a run into clauses: fewest problems, then fewest clauses,
    and free text may not reach across a connector. Pronouns and ellipses
    refer to the clause before, so parsing runs left to right over the best
    grouping found so far (a dynamic programme over atom positions)."""
    n = len(run)
    INF = float("inf")
    best: list[tuple[float, list[Understood], Optional[ClauseParse], list[str]]] = [
        (INF, [], None, [])] * (n + 1)
    best[0] = (0.0, [], previous, list(last_objects))
    for i in range(n):
        cost0, done, prev, objs = best[i]
        if cost0 == INF:
            continue
        for width in range(1, min(4, n - i) + 1):
            text = join_atoms(list(run[i:i + width]))
            parse = semantic.parse(text, previous=prev, last_objects=objs)
            if parse is not None and not parse.problem:
                spans_text = any(m.wildcards for m in parse.matches)
                if width > 1 and not spans_text and _loses_a_call(run[i:i + width], parse, semantic, prev, objs):
                    continue  # "put the light on, then dim it by twenty" is two calls, not one dim
                if width > 1 and _asks_into_act(run[i + 1:i + width], parse):
                    continue  # "my water bottle, is it on the table?" asks; it moves nothing
                if width > 1 and any(_acts_on_the_remark(a.text) for a in run[i:i + width]):
                    continue  # "sort that out" is a clause of its own: it asks for what the remark before says
                cost = 1.0 + (1.5 if spans_text else 0.1) * (width - 1)
                for m in parse.matches:
                    m.text = text
                step = Understood(text, matches=parse.matches)
                nprev, nobjs = parse, _objects_of(parse.matches) or objs
            elif width == 1:
                # A statement that is not a request ("my grandson is coming over") is cheap to leave
                # as context; an unparsed request is not.
                cost = 3.0 if is_statement(text) or _acts_on_the_remark(text) else 100.0
                step, nprev, nobjs = _question(text, parse, matcher, semantic), prev, objs
            else:
                continue
            if cost0 + cost < best[i + width][0]:
                best[i + width] = (cost0 + cost, done + [step], nprev, nobjs)
    return best[n][1]


def _asks_into_act(later: Sequence[Atom], joined: ClauseParse) -> bool:
    """A question after the first atom ("..., is it on the table?") joined into a reading that acts."""
    from .semantic import QUESTION_OPENERS

    asks = any(tokens(a.text)[:1] and tokens(a.text)[0] in QUESTION_OPENERS for a in later)
    return asks and any(m.skill is not None and _acts(m.skill) for m in joined.matches)


_SEQUENCE = frozenset({"then", "and then", "after that", "and after that", "afterwards", "finally", "and finally"})


def _loses_a_call(atoms: Sequence[Atom], joined: ClauseParse, semantic: SemanticParser,
                  previous: Optional[ClauseParse], last_objects: list[str]) -> bool:
    """Joined across "then" (the speaker's own step boundary), yet each atom read on its own
    (pronouns referring back along the way) is a clean call, and together they say more calls,
    or other values of the same call, than the joined reading keeps."""
    if not any(a.connector in _SEQUENCE for a in atoms[1:]):
        return False
    calls: list[ClauseMatch] = []
    prev, objs = previous, list(last_objects)
    for atom in atoms:
        parse = semantic.parse(join_atoms([atom]), previous=prev, last_objects=objs)
        if parse is None or parse.problem or any(m.wildcards for m in parse.matches):
            return False
        calls.extend(parse.matches)
        prev, objs = parse, _objects_of(parse.matches) or objs
    if len(calls) <= len(joined.matches):
        return False
    # Distinct calls only: "the pillbox, the bottle" read one by one are one move each, as joined.
    def call(m: ClauseMatch) -> tuple[str, tuple[tuple[str, str], ...]]:
        return m.skill.name if m.skill else "", tuple(sorted((k, str(v)) for k, v in m.slots.items()))

    said, kept = {call(m) for m in calls}, {call(m) for m in joined.matches}
    return len(said - kept) > 0 and len(said) > len(kept)


def _objects_of(matches: Sequence[ClauseMatch]) -> list[str]:
    names = []
    for m in matches:
        for slot in ("item_name", "item", "object", "object_name"):
            if slot in m.slots:
                names.append(str(m.slots[slot]))
        if m.skill is not None and ActionType(m.skill.action_type) is ActionType.SENSE and m.slots.get("target"):
            names.append(str(m.slots["target"]))
    return list(dict.fromkeys(names))


def _question(text: str, parse: Optional[ClauseParse], matcher: IntentMatcher,
              semantic: SemanticParser) -> Understood:
    template = matcher.question_for(text)
    if parse is None or not parse.problem:
        return Understood(text, question=template)
    problem = parse.problem
    skill = parse.skill
    what = skill.name.replace("_", " ")
    if problem.startswith("unknown:"):
        phrase = problem.split(":", 1)[1]
        known = _known_for(skill, semantic)
        hint = f" I know: {', '.join(known[:12])}." if known else ""
        return Understood(text, question=f"In \"{text}\", I don't know \"{phrase}\".{hint} What do you mean?")
    if problem.startswith("ambiguous:"):
        _, said, choices = problem.split(":", 2)
        return Understood(text, question=f"In \"{text}\", which {said} do you mean: {choices}?")
    if problem.startswith("option:"):
        _, value, device = problem.split(":", 2)
        options = semantic.options.get(device, [])
        return Understood(text, question=(f"\"{value}\" is not an option of the {device}; it offers: "
                                          f"{', '.join(options)}. Which one should I use?"))
    if problem.startswith("missing:"):
        slot = problem.split(":", 1)[1].strip()
        spec = semantic.fields[skill.name].get(slot)
        desc = f" ({spec.description.rstrip('.')})" if spec is not None and spec.description else ""
        return Understood(text, question=(f"I think \"{text}\" means {what}, but I need the "
                                          f"{slot.replace('_', ' ')}{desc}. What should it be?"))
    return Understood(text, question=template)


def _known_for(skill: "Skill", semantic: SemanticParser) -> list[str]:
    keys: list[str] = []
    for spec in semantic.fields[skill.name].values():
        keys.extend(k for k in spec.vocabulary if k not in keys)
    if not keys and any(n == "device" for n in semantic.fields[skill.name]):
        keys = ["devices"]
    names = []
    for key in keys:
        names.extend(e.canonical for e in semantic.linker.entries(key))
    return list(dict.fromkeys(names))


def needs_drive(call_params: Mapping[str, Any], clause: str, semantic: SemanticParser) -> tuple[str, bool]:
    """The place a look has to be taken from and whether the clause names it:
    the furniture or place the clause names, else where the object normally
    is; "" when the desk camera sees it (a desk container is named)."""
    toks = tokens(clause)
    mentions = semantic.linker.find(toks)
    for m in mentions:
        keys = m.keys
        if "containers" in keys and "furniture" not in keys and "places" not in keys:
            return "", False  # "is the pillbox on the tray?": the arm's cameras see it
    for m in mentions:
        for e in m.entries:
            if e.key == "places":
                return e.canonical, True
            if e.key == "furniture" and semantic.located.get(e.canonical):
                return semantic.located[e.canonical], True
    target = str(call_params.get("target") or "")
    return semantic.located.get(target.lower(), ""), False


MAX_REQUEST_CHARS = 1000
_CONTROL = re.compile(r"[\x00-\x08\x0b-\x1f\x7f]")


#: Addressing the robot first ("Arm, take the mug ...", "hey robot: lights off").
# "robot" is no filler word ("tell the kitchen robot that ..."): only an address to it is dropped.
_VOCATIVE = re.compile(r"^(?:(?:hey|hi|ok|okay|yo)\s+(?:robot|arm|assistant|buddy|omniact)\b\s*[,!:;.]*|"
                       r"(?:robot|arm|assistant|buddy|omniact)\s*[,!:;.]+|"
                       r"(?:robot|assistant|omniact)\s+(?!(?:arm|agent|[a-z0-9])\b))\s*", re.I)
_VOCATIVE_END = re.compile(r",\s*(?:robot|buddy)\s*([.!?]*)\s*$", re.I)


def clean_request(request: str) -> str:
    """Control characters out, whitespace collapsed, a leading address to the
    robot dropped; "" when nothing is left."""
    text = " ".join(_CONTROL.sub(" ", request or "").split())
    return _VOCATIVE_END.sub(r"\1", _VOCATIVE.sub("", text, count=1))
