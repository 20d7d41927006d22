"""Understanding a clause by meaning when no template matches it.

Three steps, each general rather than tied to sentences:

1. **Which skill.** The clause is embedded (:mod:`omniact_sdk.nlu.encoder`) and
   compared with exemplars every skill contributes: its ``examples`` (natural
   requests, optionally with fixed values after ``|``, like templates), a plain
   reading of its templates, and its description. The best skills above a
   calibrated threshold are tried in order.
2. **Which values.** Parameters are filled from the skill's schema, not from a
   sentence: names from entity linking against the deployment's world (with the
   role a preposition gives: from X is the source, into X the target), numbers
   with their units (``%`` for percent fields, degrees for temperatures), enum
   values from the usual words for them (``cooling`` -> ``cool``), free text
   from the words no other slot explains, fixed values from the nearest
   exemplar when the clause leaves them implicit (``I'm freezing`` -> heat).
3. **Whether to act.** Every content word must be explained by the skill's
   vocabulary, a name, a number or a free-text slot. A word left over ("turn on
   the *garage* light") or a required value missing makes the clause a
   question, never a guess.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import weakref
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Optional, Sequence

from ...actions import ActionType
from ...nlu.entities import EntityLinker, Mention, names_of, tokens
from ...nlu.lexicon import (DAY_WORDS, DETERMINERS, ENUM_WORDS, FILLERS, PEOPLE, SOURCE_PREPS, TARGET_PREPS,
                            drop_filler_phrases)
from ...nlu.quantities import Quantity, find_quantities
from .fields import FieldSpec, excluded_names, has_devices, resolve_vocabulary, skill_fields
from .matcher import ClauseMatch, split_fixed

if TYPE_CHECKING:
    import numpy as np

    from ...skills import Skill, SkillRegistry

log = logging.getLogger("omniact.planners.intent")

#: Function words that never need explaining.
STOPWORDS = frozenset("""i me my mine myself you your yours we us our it its they them their he she him her
is are am be been being was were do does did done doing can could would will should shall may might must
to of for in on at by with from into onto about as than then there here this that these those what which who
whom whose when where how why if or and but so not no yes all any some every each both either one ones
a an the s t m re ll ve d im i'm it's that's there's what's let's don't can't won't isn't aren't
now right just also too as well again please kindly thanks thank really very bit little lot quite
gonna wanna gotta like okay ok hey hi oh um uh er so well up down out off over back away
go get make let know want need think guess mind time moment currently
first firstly next lastly afterwards meanwhile anyway anyways exactly actually honestly literally basically
already still yet ever even though sure sec second minute bit real quick quickly soon whenever gone
looks like seems seem feel feels would love like'd i'd you'd we'd could've kind sort
have has had having once around instead anything something way bump crank ever much""".split())

#: Words that introduce a free-text value, by parameter name; a skill can say it with
#: ``Field(json_schema_extra={"introduced_by": [...]})``.
FREE_TEXT_MARKERS: dict[str, tuple[str, ...]] = {
    "location": ("in", "for", "at", "around", "near"),
    "timezone": ("in", "for", "at"),
    "message": ("saying", "that", "say", "says", "with", "telling", "know"),
    "query": ("for", "about", "on", "up"),
    "title": ("about", "on", "of", "for", "is", "are", "was"),
    "content": ("that", "remember", "note", "mind", "on"),
    "topic": ("to", "on"),
    "track": ("track", "song"),
    "option_text": ("to", "into", "on"),
    "recipient": ("to", "tell", "message", "ask", "let", "inform"),
}
QUESTION_OPENERS = frozenset("is are was were does do did has have where what which how when who whats wheres "
                             "hows".split())
ELLIPSIS_WORDS = frozenset("too also well likewise same either".split())
NEGATIONS = frozenset("no not without dont don't never".split())
#: Enum values named by generic words; a specific value in the same clause wins.
#: "heat it to 25 today": said of a skill with no time to set, the moment is now anyway.
MOMENT_WORDS = frozenset("today tonight now morning evening afternoon".split())
GENERIC_VALUES = frozenset({"set", "on", "play", "list"})
MASK = "something"
#: Free-text parameters that take any words; other short ones take only words the
#: skill itself uses (its examples, templates, description): "music", "tech".
OPEN_TEXT = frozenset({"query", "message", "content", "title", "location", "timezone", "track", "item", "name",
                       "entity_id", "tracking_number", "text", "note", "option_text", "recipient"})
#: Free-text values that are whole statements: their subject and negation are meaning
#: ("I don't drink coffee after 3pm" is not "drink coffee after 3pm").
STATEMENTS = frozenset({"content", "message"})
STATEMENT_HEADS = frozenset("i we you he she they it my our your his her their no not never don't dont "
                            "can't cant cannot won't doesn't didn't isn't aren't".split())
#: Free-text names whose head noun is a word of the skill itself ("the kitchen robot").
HEADED_NAMES = frozenset({"recipient"})
#: Free-text places a later "there" can refer back to.
PLACE_SLOTS = ("location", "timezone")
TIME_SLOTS = frozenset({"start", "end", "day", "date", "when"})


@dataclass
class Exemplar:
    skill: str
    text: str
    fixed: dict[str, Any] = field(default_factory=dict)
    weight: float = 1.0


@dataclass
class Candidate:
    skill: "Skill"
    score: float
    exemplar: Exemplar


@dataclass
class ClauseParse:
    """A clause understood as one skill, possibly with several instances (two objects)."""

    skill: "Skill"
    score: float
    matches: list[ClauseMatch]
    problem: str = ""


def _names_a_level(toks: Sequence[str], start: int, end: int) -> bool:
    """The words at [start, end) are the name of a number said with them ("volume 50", "at 50 volume")."""
    def number(i: int) -> bool:
        return 0 <= i < len(toks) and bool(find_quantities([toks[i]]))

    return (number(end) or number(start - 1) or (start >= 2 and toks[start - 1] in ("percent", "%") and number(start - 2)))


def _template_readings(template: str) -> list[str]:
    """``"(turn|switch) on [the] {device}"`` -> ["turn on device", "switch on the device"]."""
    sentence, _ = split_fixed(template)
    sentence = re.sub(r"\{(\w+)(?::(\w+))?\}", MASK, sentence)

    def pick(text: str, last: bool, keep_optional: bool) -> str:
        prev = None
        while prev != text:
            prev = text
            text = re.sub(r"\[([^\[\]]*)\]", (lambda m: m.group(1)) if keep_optional else "", text)
            text = re.sub(r"\(([^()]*)\)", lambda m: m.group(1).split("|")[-1 if last else 0], text)
        return " ".join(text.split())

    return list(dict.fromkeys([pick(sentence, False, False), pick(sentence, True, True)]))


def _cache_dir() -> Path:
    base = os.environ.get("OMNIACT_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "omniact")
    return Path(base) / "embeddings"


class MeaningIndex:
    """Exemplar embeddings of every skill, built once per registry."""

    def __init__(self, registry: "SkillRegistry", encoder: Any) -> None:
        import numpy as np

        self.registry = registry
        self.encoder = encoder
        self.exemplars: list[Exemplar] = []
        self.cue_words: dict[str, set[str]] = {}
        self.known_words: dict[str, set[str]] = {}
        self._distinctive: dict[str, set[str]] = {}
        self._stems: dict[str, set[str]] = {}
        self._markers: dict[tuple[str, str], tuple[str, ...]] = {}
        self._cue_only: dict[str, set[str]] = {}
        values: set[str] = set()
        for skill in registry:
            texts: list[Exemplar] = []
            for raw in getattr(skill, "examples", ()) or ():
                # <...> marks a free-text value in an example: part of its meaning, not of the skill's words.
                sentence, fixed = split_fixed(raw)
                values.update(w for v in re.findall(r"<([^>]*)>", sentence) for w in tokens(v))
                texts.append(Exemplar(skill.name, re.sub(r"[<>]", "", sentence), fixed, 1.0))
                if "<" in sentence:
                    texts.append(Exemplar(skill.name, re.sub(r"<[^>]*>", MASK, sentence), fixed, 0.97))
            for raw in skill.sentences:
                sentence, fixed = split_fixed(raw)
                for reading in _template_readings(raw):
                    texts.append(Exemplar(skill.name, reading, fixed, 0.97))
            if not texts:
                continue  # a skill with neither examples nor templates is not for offline planning
            desc = (skill.description or "").split(".")[0].strip()
            if desc:
                texts.append(Exemplar(skill.name, desc, {}, 0.9))
            words: set[str] = set()
            for raw in getattr(skill, "examples", ()) or ():
                words.update(tokens(re.sub(r"<[^>]*>", " ", split_fixed(raw)[0])))
            for ex in texts:
                if ex.weight == 0.97 and MASK not in ex.text:  # template readings
                    words.update(tokens(ex.text))
            for raw in skill.sentences:
                words.update(tokens(re.sub(r"[\[\]()|{}]", " ", split_fixed(raw)[0])))
            self.cue_words[skill.name] = words
            self.known_words[skill.name] = words | set(tokens(skill.description or ""))
            self.exemplars.extend(texts)
        self.all_cue = set().union(*self.cue_words.values()) if self.cue_words else set()
        self.matrix = self._embed([e.text for e in self.exemplars]) if self.exemplars else np.zeros((0, 1))
        self.weights = np.array([e.weight for e in self.exemplars], dtype=np.float32)

    def _embed(self, texts: list[str]) -> "np.ndarray":
        import numpy as np

        key = hashlib.sha256(("\n".join([self.encoder.name] + texts)).encode("utf-8")).hexdigest()[:24]
        path = _cache_dir() / f"{key}.npy"
        try:
            arr = np.load(path)
            if arr.shape == (len(texts), self.encoder.dim):
                return arr
        except (OSError, ValueError):
            pass
        arr = self.encoder.encode(texts)
        try:  # a read-only home only costs the next start its embedding time
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp.npy")
            np.save(tmp, arr)
            os.replace(tmp, path)
        except OSError:
            pass
        return arr

    def markers(self, skill: str, param: str) -> tuple[str, ...]:
        """Words that introduce a free-text value: the defaults for the parameter name,
        the word before ``{param}`` in the skill's templates, and the word before a
        ``<value>`` in its examples when the skill has one free-text parameter."""
        key = (skill, param)
        if key not in self._markers:
            found = list(FREE_TEXT_MARKERS.get(param, ()))
            s = next((x for x in self.registry if x.name == skill), None)
            if s is not None:
                found.extend(str(w).lower() for w in _properties(s).get(param, {}).get("introduced_by", ()))
                for raw in s.sentences:
                    template = split_fixed(raw)[0]
                    for m in re.finditer(r"(\w+)\]?\s*\{" + re.escape(param) + r"\}", template):
                        found.append(m.group(1).lower())
                    for m in re.finditer(r"\(([^()]*)\)\s*\{" + re.escape(param) + r"\}", template):
                        found.extend(w.strip().split()[-1].lower() for w in m.group(1).split("|") if w.strip())
                # Words before "<" belong to the one open value; with two ("to <whom> saying <what>") they are ambiguous.
                free = [n for n, f in skill_fields(s).items() if f.kind == "text" and (not f.vocabulary or n in OPEN_TEXT)]
                if free == [param]:
                    for raw in s.examples:
                        for m in re.finditer(r"(\w+)\s*<", raw):
                            found.append(m.group(1).lower())
            self._markers[key] = tuple(dict.fromkeys(w for w in found if w not in ("the", "a", "my")))
        return self._markers[key]

    def cue_stems(self, skill: str) -> set[str]:
        if skill not in self._stems:
            self._stems[skill] = {_stem(w) for w in self.cue_words.get(skill, set())}
        return self._stems[skill]

    def distinctive(self, skill: str) -> set[str]:
        """The skill's content words that at most one other skill also uses: "list",
        "checklist", "volume" are evidence; "put", "set", "turn" are not."""
        if skill not in self._distinctive:
            counts: dict[str, int] = {}
            for name in self.cue_words:
                for w in cue_only(self, name):
                    counts[w] = counts.get(w, 0) + 1
            self._distinctive[skill] = {w for w in cue_only(self, skill) if counts.get(w, 0) <= 2}
        return self._distinctive[skill]

    def masked(self, toks: Sequence[str], keep: set[int]) -> str:
        """Words no skill uses (a topic, a name, a message) replaced by one placeholder,
        so that "what is mqtt" reads like "what is <something>"."""
        out: list[str] = []
        for i, t in enumerate(toks):
            unknown = i not in keep and t not in STOPWORDS and t not in self.all_cue and not _is_number_word(t)
            if unknown:
                if not out or out[-1] != MASK:
                    out.append(MASK)
            else:
                out.append(t)
        return " ".join(out)

    def rank(self, text: str, *, top: int = 4, masked: str = "") -> list[Candidate]:
        if not self.exemplars:
            return []
        vecs = self.encoder.encode([text, masked] if masked and masked != text else [text])
        sims = self.matrix @ vecs.T
        if sims.shape[1] > 1:  # the placeholder reading helps with unknown names, a little less sure
            sims[:, 1] -= 0.06
        sims = sims.max(axis=1) * self.weights
        best: dict[str, tuple[float, int]] = {}
        for i, s in enumerate(sims):
            name = self.exemplars[i].skill
            if name not in best or s > best[name][0]:
                best[name] = (float(s), i)
        said = set(tokens(text))
        for name in best:
            if said & self.name_words(name):  # "what does the encyclopedia say": the skill's own name
                best[name] = (best[name][0] + NAME_BONUS, best[name][1])
        ranked = sorted(best.items(), key=lambda kv: -kv[1][0])[:top]
        return [Candidate(self.registry.get(n), s, self.exemplars[i]) for n, (s, i) in ranked]

    def name_words(self, skill: str) -> set[str]:
        """Words of the skill's own name that no other skill uses ("encyclopedia",
        "weather", "shopping"): lexical evidence the embedding can underrate."""
        key = ("name", skill)
        if key not in self._markers:
            others: set[str] = set()
            for name in self.cue_words:
                if name != skill:
                    others |= self.cue_words[name] | set(name.split("_"))
            own = set(skill.split("_")) & self.cue_words.get(skill, set())
            self._markers[key] = tuple(sorted(w for w in own if w not in others and w not in STOPWORDS
                                              and len(w) > 3))
        return set(self._markers[key])

    def nearest(self, text: str, skill: str) -> list[tuple[float, Exemplar]]:
        v = self.encoder.encode([text])[0]
        out = [(float(self.matrix[i] @ v), e) for i, e in enumerate(self.exemplars) if e.skill == skill]
        return sorted(out, key=lambda p: -p[0])


def _phrase_at(toks: Sequence[str], phrase: Sequence[str], start: int = 0) -> int:
    n = len(phrase)
    for i in range(start, len(toks) - n + 1):
        if list(toks[i:i + n]) == list(phrase):
            return i
    return -1


def _role(toks: Sequence[str], start: int) -> str:
    """'source', 'target' or '' from the preposition in front of a mention."""
    j = start - 1
    while j >= 0 and toks[j] in DETERMINERS:
        j -= 1
    for width in (3, 2, 1):
        if j - width + 1 < 0:
            continue
        prep = " ".join(toks[j - width + 1:j + 1])
        if prep in SOURCE_PREPS:
            return "source"
        if prep in TARGET_PREPS:
            return "target"
    return ""


@dataclass
class _Fill:
    slots: dict[str, Any] = field(default_factory=dict)
    said: dict[str, str] = field(default_factory=dict)
    wild: list[str] = field(default_factory=list)
    used: set[int] = field(default_factory=set)
    instances: list[str] = field(default_factory=list)  # several objects: one call each
    instance_slot: str = ""
    problem: str = ""
    unknown: str = ""
    unclaimed: set[int] = field(default_factory=set)  # names no slot took: never explained by skill words
    claimed: set[int] = field(default_factory=set)  # tokens of names a slot took
    from_exemplar: set[str] = field(default_factory=set)  # slots the nearest exemplar filled
    exemplar_sim: float = 0.0


#: A reason or purpose clause at the end ("... so the baby can sleep", "... because I can't see"):
#: why, not what.
_REASON_CLAUSE = re.compile(r"\s+(?:so(?: that)?|because|since|cause|'cause|cos)\s+(?:i|we|you|he|she|they|it|"
                            r"the \w+|my \w+|our \w+)(?:'m|'re|'s)?\s+(?:can|could|will|would|won't|can't|don't|"
                            r"doesn't|am|is|are|need|needs|want|wants|have|has|get|gets|keep|keeps)\b.*$", re.I)
#: Added to a skill's score when the request says a word of the skill's own name.
NAME_BONUS = 0.1
_PLACE_PREPS = frozenset("in on at into onto from under behind near beside by inside outside over".split())


class SemanticParser:
    """Clause -> skill call by meaning; see the module docstring."""

    def __init__(self, registry: "SkillRegistry", world: Mapping[str, Sequence[str]], encoder: Any, *,
                 threshold: float = 0.42, sure: float = 0.7, slack_score: float = 0.55,
                 weak_text_score: float = 0.55,
                 index: Optional[MeaningIndex] = None) -> None:
        self.registry = registry
        self.world = {k: list(v) for k, v in world.items()}
        self.encoder = encoder
        self.threshold = threshold
        self.sure = sure
        self.slack_score = slack_score
        self.weak_text_score = weak_text_score
        self.index = index or MeaningIndex(registry, encoder)
        self.linker = EntityLinker(self.world, keys=[k for k in self.world if k not in ("located", "options")])
        # A name slot whose lists this world leaves empty ("recipient": no agents known) takes
        # any words, like free text: otherwise its skill could never be planned.
        self.fields = {s.name: {n: _open_if_unnamed(f, self.world) for n, f in skill_fields(s).items()}
                       for s in registry}
        self.vocab = {name: {n: resolve_vocabulary(f.vocabulary, self.world) for n, f in fs.items()}
                      for name, fs in self.fields.items()}
        self.excluded = {name: {n: excluded_names(f.vocabulary, self.world) for n, f in fs.items()}
                         for name, fs in self.fields.items()}
        self.located = _pairs(self.world.get("located", []))
        # A skill for a kind of device this deployment has none of ("control_switch" with no plug) cannot
        # act: "the only one" it would default to does not exist.
        self.unavailable = {name for name, fs in self.fields.items() if not has_devices(fs, self.world)}
        #: Values standing instructions give a call (skill, slots so far) -> {slot: value}; set per request.
        self.standing: Optional[Any] = None
        self._possessors: frozenset[str] = frozenset()  # of the clause being parsed
        self._quotes: list[list[str]] = []  # its quoted spans, as tokens
        self._vocab_words: Optional[set[str]] = None
        self._by_length: dict[int, list[str]] = {}
        self.options = {k: [o.strip() for o in v.split(";") if o.strip()]
                        for k, v in _pairs(self.world.get("options", [])).items()}

    def drive_skill(self) -> Optional[tuple["Skill", str]]:
        """The skill that moves the robot to a named place, and its place parameter."""
        for skill in self.registry:
            if ActionType(skill.action_type) is not ActionType.ACT:
                continue
            slot = next((n for n, f in self.fields[skill.name].items() if "places" in f.vocabulary), None)
            if slot is not None:
                return skill, slot
        return None

    def plausible_wildcards(self, match: ClauseMatch) -> bool:
        """A template's free-text value for a closed slot must be one the slot's
        description names ("podcast", not "podcast at volume 35 and dim the lamp")."""
        if match.skill is None:
            return True
        specs = self.fields.get(match.skill.name, {})
        for slot in match.wildcards:
            spec = specs.get(slot)
            if spec is None or spec.name in OPEN_TEXT or spec.name in TIME_SLOTS:
                continue
            allowed = {" ".join(tokens(q)) for q in _quoted(spec.description)}
            if allowed and " ".join(tokens(str(match.slots.get(slot, "")))) not in allowed:
                return False
        return True

    def ambiguous_names(self, match: ClauseMatch) -> Optional[tuple[str, list[str]]]:
        """A name slot filled from words that name several things (singular "bowl")."""
        specs = self.fields.get(match.skill.name, {}) if match.skill is not None else {}
        for slot, said in match.slot_text.items():
            spec = specs.get(slot)
            if spec is None or not spec.vocabulary or slot in match.wildcards:
                continue
            toks = tokens(said)
            found = self.linker.find(toks)
            if len(found) != 1 or found[0].plural:
                continue
            names = sorted({e.canonical for e in found[0].entries
                            if e.key in self.vocab[match.skill.name][slot]})  # type: ignore[union-attr]
            if len(names) > 1 and not any(n.lower() == found[0].text for n in names):
                return found[0].text, names
        return None

    # -- one clause ------------------------------------------------------------
    def parse(self, text: str, *, previous: Optional[ClauseParse] = None,
              last_objects: Sequence[str] = ()) -> Optional[ClauseParse]:
        text = _REASON_CLAUSE.sub("", text)
        # Whose a thing is ("grandma's pills") is no thing to act on; a person as the subject is.
        self._possessors = frozenset(re.findall(r"(\w+)['’]s\b", text.lower()))
        # A quoted span is a literal value ("play 'Here Comes the Sun'"): the free text, said outright.
        self._quotes = [q for q in (tokens(m) for m in _QUOTED.findall(text)) if q]
        toks = self._of_phrases(self.linker.numbered(self._comparatives(self._spell(
            [t for t in drop_filler_phrases(tokens(text)) if t not in FILLERS]))))
        if not any(t.isalnum() for t in toks):
            return None
        if previous is not None and "one" in toks:  # "and the entrance one?" -> "and the entrance light?"
            head = _head_noun(previous)
            if head:
                toks = [head if t == "one" else t for t in toks]
        mentions = self.linker.find(toks)
        quantities = find_quantities(toks)
        # An elliptic clause ("and the entrance light too", "then the cup onto the tray")
        # has names and no words of any skill: it repeats the previous skill.
        if previous is not None and (mentions or quantities) and self._elliptic(toks, mentions, quantities):
            again = self._fill(Candidate(previous.skill, previous.score, Exemplar(previous.skill.name, "", {})),
                               toks, mentions, quantities, last_objects, inherit=previous)
            if not again.problem:
                return again
            # "turn off the AC, the entrance light": the same words said of another thing.
            said = self._substituted(previous, toks, mentions)
            if said:
                other = self.parse(said, last_objects=last_objects)
                if other is not None and not other.problem:
                    return other
        question = bool(toks) and toks[0] in QUESTION_OPENERS
        named = {i for m in mentions for i in range(m.start, m.end)}
        cands = self.index.rank(" ".join(toks), masked=self.index.masked(toks, named))
        first_problem: Optional[ClauseParse] = None
        reading: Optional[ClauseParse] = None
        for cand in cands:
            if cand.score < self.threshold:
                break
            if question and not _reads_only(cand.skill):
                continue  # "is the light on?" asks; it does not switch anything
            if cand.skill.name in self.unavailable:
                continue
            attempt = self._fill(cand, toks, mentions, quantities, last_objects, previous=previous)
            if not attempt.problem:
                if question or reading is None and not _reads_only(cand.skill):
                    return attempt
                if reading is not None and not _reads_only(cand.skill):
                    if self._names_an_action(attempt, toks):
                        return attempt
                    continue
                # "reading desk light on, please" is not a question: a skill that acts and
                # understands all of it goes first; the reading stands if none does.
                reading = reading or attempt
                continue
            if first_problem is None:
                first_problem = attempt
        return reading or first_problem

    def _beside_the_point(self, toks: list[str], i: int) -> bool:
        """A person the request is for or about ("put *grandma's* pills", "for *grandpa*"),
        not one it is said of ("the *baby* sleeps next to ...", a remark)."""
        t = toks[i]
        if t not in PEOPLE and _stem(t) not in PEOPLE:
            return False
        return t in self._possessors or (i > 0 and toks[i - 1] not in DETERMINERS)

    def _comparatives(self, toks: list[str]) -> list[str]:
        """ "more bright" -> "brighter", "more cold" -> "colder", when the parser knows that word."""
        vocab = self._vocabulary()
        out: list[str] = []
        i = 0
        while i < len(toks):
            if toks[i] == "more" and i + 1 < len(toks):
                w = toks[i + 1]
                forms = (w + "er", w + "r", w[:-1] + "ier" if w.endswith("y") else "", w + w[-1] + "er")
                known = next((f for f in forms if f and f in vocab), "")
                if known:
                    out.append(known)
                    i += 2
                    continue
            out.append(toks[i])
            i += 1
        return out

    def _of_phrases(self, toks: list[str]) -> list[str]:
        """ "lamp of reading desk" -> "reading desk lamp", when only the turned
        phrase names one thing of the world (as people who think in another
        language often say it)."""
        i = 1
        while i < len(toks) - 1:
            if toks[i] != "of" or self.linker.find(toks[i - 1:i]) and self.linker.find(toks[i - 1:i])[0].entries:
                i += 1
                continue
            start = i + 2 if toks[i + 1] in DETERMINERS else i + 1
            for k in (3, 2, 1):
                tail = toks[start:start + k]
                if len(tail) < k:
                    continue
                turned = tail + [toks[i - 1]]
                found = self.linker.find(turned, fuzzy=True)
                if len(found) == 1 and found[0].start == 0 and found[0].end == len(turned) and \
                        not any(m.start == 0 and m.end == len(tail) for m in self.linker.find(tail, fuzzy=False)):
                    toks = toks[:i - 1] + turned + toks[start + k:]
                    break
            i += 1
        return toks

    def _takes_times(self, skill: "Skill") -> bool:
        """A parameter that could hold "today" or "tonight" (a date, a time, free text)."""
        return any(re.search(r"start|end|date|day|time|when", name) or (f.kind == "text" and not f.vocabulary)
                   for name, f in self.fields[skill.name].items())

    def _names_an_action(self, parse: ClauseParse, toks: list[str]) -> bool:
        """The clause itself says what the skill is to do: the words of an enum value
        it chose are in it ("reading desk light on"), not only in the nearest exemplar."""
        fields = self.fields[parse.skill.name]
        for m in parse.matches:
            for name, spec in fields.items():
                value = m.slots.get(name)
                if spec.kind != "enum" or value is None:
                    continue
                words = {str(value), str(value).replace("_", " ")} | set(ENUM_WORDS.get(str(value), ()))
                if any(_phrase_at(toks, tokens(w)) >= 0 for w in words):
                    return True
        return False

    def _spell(self, toks: list[str]) -> list[str]:
        """Typos and texting shorthand to the words the parser knows ("wether" -> weather,
        "teh" -> the, "tmrw" -> tomorrow); names are corrected by the entity linker."""
        vocab = self._vocabulary()
        english = getattr(self.encoder, "words", lambda: frozenset())()
        out = []
        for k, t in enumerate(toks):
            if t in TEXTING:
                out.extend(TEXTING[t].split())
                continue
            if t in ("2", "4") and 0 < k < len(toks) - 1 and toks[k - 1].isalpha() and \
                    toks[k - 1] not in _NUMBER_LEADS and toks[k + 1] in DETERMINERS:
                out.append("to" if t == "2" else "for")  # "go 2 the entrance": a word between words, no number
                continue
            if t in vocab or t in english or len(t) < 4 or not t.isalpha() or _stem(t) in vocab:
                out.append(t)  # a word, only not one the skills use: leave it (and maybe ask)
                continue
            # One edit (a transposition counts as one) for short words, two for long ones;
            # ties go to the same length and the same first letter ("trun" -> turn, not run).
            limit = 1 if len(t) <= 5 else 2
            best, key = t, None
            for w in self._by_length.get(len(t), []) + self._by_length.get(len(t) - 1, []) + \
                    self._by_length.get(len(t) + 1, []):
                d = _osa(t, w)
                if d <= limit:
                    k = (d, len(w) != len(t), w[0] != t[0], w)
                    if key is None or k < key:
                        best, key = w, k
            out.append(best)
        return out

    def _vocabulary(self) -> set[str]:
        if self._vocab_words is None:
            words = set(self.index.all_cue) | set(STOPWORDS) | set(FILLERS) | set(DAY_WORDS)
            for phrases in ENUM_WORDS.values():
                for p in phrases:
                    words.update(tokens(p))
            for phrase in self.linker.index:
                words.update(phrase)
            words.update(_NUMBER_WORDS)
            words = {w for w in words if w.isalpha()}
            self._vocab_words = words
            self._by_length = {}
            for w in words:
                if len(w) >= 3:
                    self._by_length.setdefault(len(w), []).append(w)
        return self._vocab_words

    def _substituted(self, previous: ClauseParse, toks: Sequence[str], mentions: Sequence[Mention]) -> str:
        """The previous clause with its last name replaced by the names of this one."""
        text = previous.matches[0].text if previous.matches else ""
        ptoks = self._spell(tokens(text))
        pm = self.linker.find(ptoks)
        if not pm:
            return ""
        last = pm[-1]
        names = " ".join(" ".join(toks[m.start:m.end]) for m in mentions)
        return " ".join(ptoks[:last.start] + [names] + ptoks[last.end:])

    def _elliptic(self, toks: Sequence[str], mentions: Sequence[Mention],
                  quantities: Sequence[Quantity] = ()) -> bool:
        """Names and numbers only ("and the entrance light too", "..., 19 degrees")."""
        inside = {i for m in list(mentions) + list(quantities) for i in range(m.start, m.end)}
        rest = [t for i, t in enumerate(toks) if i not in inside]
        return all(t in STOPWORDS or t in DETERMINERS or t in ELLIPSIS_WORDS or t in TARGET_PREPS
                   or t in SOURCE_PREPS or _is_number_word(t) for t in rest)

    def _fill(self, cand: Candidate, toks: list[str], mentions: list[Mention], quantities: list[Quantity],
              last_objects: Sequence[str], inherit: Optional[ClauseParse] = None,
              previous: Optional[ClauseParse] = None) -> ClauseParse:
        skill = cand.skill
        specs = self.fields[skill.name]
        f = _Fill()
        cue = self.index.cue_words.get(skill.name, set())
        # Fixed values: from the nearest exemplars of this skill that fix a parameter the clause leaves open.
        nearest = self.index.nearest(" ".join(toks), skill.name)
        self._fill_enums(specs, toks, f, nearest, inherit)
        self._fill_names(skill.name, specs, toks, mentions, f, last_objects, inherit, previous or inherit)
        if f.problem:
            return self._result(cand, f)
        self._fill_options(specs, toks, quantities, f)
        self._fill_numbers(skill.name, specs, toks, quantities, f)
        if inherit is not None and inherit.matches:
            before = inherit.matches[-1].slots
            # "light on at eighty and the entrance light off": a clause that says another operation
            # takes the names it leaves open, not the settings of the one before.
            changed = any(k in before and str(before[k]) != str(v) for k, v in f.slots.items()
                          if specs.get(k) is not None and not specs[k].vocabulary)
            for slot, value in before.items():
                if slot not in f.slots and slot in specs and not (changed and not specs[slot].vocabulary):
                    f.slots[slot] = value
                    f.said[slot] = str(value)
        self._fill_time(specs, toks, f)
        self._fill_there(specs, toks, f, previous or inherit)
        self._fill_from_exemplar(specs, f, nearest, toks)
        self._apply_level_rule(skill, toks, quantities, f)
        self._fill_free_text(skill.name, specs, toks, f, cue)
        self._check_options(specs, f)
        # A name another slot's value was read from ("home" of "to *home* mode" is the option)
        # is explained whole: the rest of it ("mode") says what kind of value that was.
        values = {str(v).lower() for v in f.slots.values()}
        for m in mentions:
            span = set(range(m.start, m.end))
            if span & f.unclaimed and span & f.used:
                f.unclaimed -= span
                f.used |= span
            elif not span & f.used and any(e.canonical.lower() in values for e in m.entries):
                # "what temperature is the water heater at": the same thing named twice.
                f.unclaimed -= span
                f.used |= span
        self._carrier_named(specs, toks, mentions, f)
        # Every content word must be explained.
        in_quantity = {i for q in quantities for i in range(q.start, q.end)}
        stems = self.index.cue_stems(skill.name)
        info = _reads_only(skill)
        leftover = [i for i, t in enumerate(toks) if i not in f.used and (i in in_quantity or i in f.unclaimed or (
            t not in STOPWORDS and t not in cue and _stem(t) not in stems and t not in ELLIPSIS_WORDS
            and not self._beside_the_point(toks, i)
            and not _is_number_word(t) and not (info and t in INFO_VERBS)
            and not (t in MOMENT_WORDS and not self._takes_times(skill))))]
        if not self._names_a_value(leftover, toks, specs, f):
            leftover = self._forgivable(leftover, toks, mentions, quantities, cue, cand.score)
        if leftover and not f.problem:
            words = " ".join(toks[i] for i in leftover)
            f.problem = f"unexplained: {words}"
            f.unknown = _span_text(toks, leftover)
        missing = [n for n, s in specs.items() if s.required and n not in f.slots]
        if missing and self.standing is not None and not f.problem:
            # "put my pillbox away" after "my pillbox goes on the tray": a standing instruction says it.
            for name, value in self.standing(skill.name, dict(f.slots)).items():
                if name in missing:
                    f.slots[name] = value
            missing = [n for n, s in specs.items() if s.required and n not in f.slots]
        if missing and not f.problem:
            f.problem = f"missing: {missing[0]}"
        # An acting skill must be told something: "it's so noisy" is no request to play.
        if not f.problem and not _reads_only(skill) and not (set(f.said) - set(f.from_exemplar)) and \
                f.exemplar_sim < 0.75 and not inherit:
            f.problem = "vague"
        # Evidence: a word of the skill's own, unless the meaning is unmistakable.
        if not f.problem and cand.score < self.sure and not inherit:
            own = self.index.distinctive(skill.name)
            own_stems = {_stem(w) for w in own}
            # An option the clause names of the device it set ("set *away* mode") is evidence too.
            said_option = any(str(f.slots.get(k, "")).lower() in {o.lower() for o in self.options.get(
                str(f.slots.get("device", "")).lower(), [])} for k in ("option_text", "option", "mode"))
            if not said_option and not any(t in own or _stem(t) in own_stems for t in toks):
                f.problem = "no evidence"
        # A parse that is mostly one free-text value needs a close exemplar ("open the garage door"
        # is no checklist name).
        if not f.problem and f.wild and cand.score < self.sure:
            wild = sum(len(tokens(str(f.slots[w]))) for w in f.wild if w in f.slots)
            content = sum(t not in STOPWORDS for t in toks)
            if wild * 2 >= max(1, content) and cand.score < self.weak_text_score:
                f.problem = "weak"
        return self._result(cand, f)

    def _carrier_named(self, specs: Mapping[str, FieldSpec], toks: list[str], mentions: list[Mention],
                       f: _Fill) -> None:
        """"take the cup *on your tray* to the sofa": where a filled slot's value is, when
        that slot's own description names the place ("item carried on the tray"), is
        explained by it, not a target of its own."""
        for name in f.slots:
            spec = specs.get(name)
            if spec is None or not spec.description:
                continue
            desc = " ".join(tokens(spec.description))
            for m in mentions:
                span = set(range(m.start, m.end))
                if span & f.used or not any(re.search(rf"\b(?:on|in) the {re.escape(' '.join(tokens(e.canonical)))}\b",
                                                      desc) for e in m.entries):
                    continue
                j = m.start - 1
                while j >= 0 and (toks[j] in DETERMINERS or toks[j] in ("your", "my")):
                    j -= 1
                if j >= 0 and toks[j] in ("on", "in", "onto", "from"):
                    f.used |= span | set(range(j, m.start))

    @staticmethod
    def _names_a_value(leftover: list[int], toks: list[str], specs: Mapping[str, FieldSpec], f: _Fill) -> bool:
        """Two or more content words in a row left over while a free-text slot is open ("play
        *moonlight sonata* at 35"): a name the parser could not place, not chatter to drop."""
        if not any(n in OPEN_TEXT and s.kind == "text" and not s.vocabulary and n not in f.slots
                   for n, s in specs.items()):
            return False
        run = 0
        for a, b in zip(leftover, leftover[1:]):
            run = run + 1 if b == a + 1 and toks[a] not in STOPWORDS and toks[b] not in STOPWORDS else 0
            if run:
                return True
        return False

    def _forgivable(self, leftover: list[int], toks: list[str], mentions: list[Mention],
                    quantities: list[Quantity], cue: set[str], score: float) -> list[int]:
        """Stray words in a clearly understood clause ("... when you get a *sec*",
        "where did the sponge *end* up") are chatter. What is never forgiven: a word
        in front of a name or of the skill's own noun ("the *garage* light"), the
        head of a noun phrase ("the *window*", "in the *garage*"), a number, a word
        of another skill, a word no dictionary knows (a name), the first word of the
        clause (its verb), and more strays than the clause has words understood."""
        if not leftover or score < self.slack_score:
            return leftover
        if any(t in ("then", "afterwards") and i < max(leftover) for i, t in enumerate(toks)):
            return leftover  # words after "then" are the next request, never chatter of this one
        english = getattr(self.encoder, "words", lambda: frozenset())()
        content = [t for t in toks if t not in STOPWORDS]
        if len(content) < 3 + len(leftover) or len(leftover) > 2:
            return leftover
        starts = {m.start for m in mentions} | {q.start for q in quantities}
        for i in leftover:
            nxt = i + 1
            while nxt < len(toks) and toks[nxt] in DETERMINERS:
                nxt += 1
            modifies = nxt in starts or (nxt < len(toks) and toks[nxt] in cue and toks[nxt] not in STOPWORDS)
            k = i - 1  # "the fan to *turbo*", "up to my *bedroom*": what a preposition introduces is a value
            while k > 0 and toks[k] in DETERMINERS:
                k -= 1
            modifies = modifies or toks[k] in ("to", "at", "into", "onto", "on", "in")
            # The head of a noun phrase: after a determiner or a preposition (with its determiner).
            j = i - 1
            while j >= 0 and toks[j] in DETERMINERS:
                j -= 1
            head = len(leftover) > 1 and (j < i - 1 or (j >= 0 and toks[j] in _PLACE_PREPS))
            in_number = any(q.start <= i < q.end for q in quantities)
            elsewhere = toks[i] in self.index.all_cue  # a word of another skill starts another request
            named = any(m.start <= i < m.end for m in mentions)
            known = len(leftover) == 1 or toks[i] in english
            if modifies or head or in_number or elsewhere or named or i == 0 or not known:
                return leftover
        return []

    def _result(self, cand: Candidate, f: _Fill) -> ClauseParse:
        skill = cand.skill
        template = f"meaning:{cand.exemplar.text}"
        base = ClauseMatch(text="", skill=skill, slots=dict(f.slots), slot_text=dict(f.said),
                           wildcards=tuple(f.wild), template=template)
        matches = [base]
        if len(f.instances) > 1 and f.instance_slot:
            matches = []
            for name in f.instances:
                slots = {**f.slots, f.instance_slot: name}
                said = {**f.said, f.instance_slot: name}
                matches.append(ClauseMatch(text="", skill=skill, slots=slots, slot_text=said,
                                           wildcards=tuple(f.wild), template=template))
        problem = f.problem
        if problem.startswith("unexplained") and f.unknown:
            problem = f"unknown:{f.unknown}"
        return ClauseParse(skill=skill, score=cand.score, matches=matches, problem=problem)

    # -- enums -------------------------------------------------------------------
    def _fill_enums(self, specs: Mapping[str, FieldSpec], toks: list[str], f: _Fill,
                    nearest: list[tuple[float, Exemplar]], inherit: Optional[ClauseParse]) -> None:
        for name, spec in sorted(specs.items(), key=lambda kv: not kv[1].required):
            if spec.kind != "enum":
                continue
            options = list(spec.enum)
            best: Optional[tuple[int, int, int, Any, int]] = None  # (generic, -length, start, value, end)
            first_generic: Optional[tuple[int, int, int, Any, int]] = None
            spans: list[tuple[int, int, int, Any, int]] = []
            for value in options:
                words = {str(value), str(value).replace("_", " ")} | set(ENUM_WORDS.get(str(value), ()))
                for w in words:
                    phrase = tokens(w)
                    pos = _phrase_at(toks, phrase)
                    while pos >= 0 and (any(i in f.used for i in range(pos, pos + len(phrase)))
                                        or (pos > 0 and toks[pos - 1] in NEGATIONS)):
                        if pos > 0 and toks[pos - 1] in NEGATIONS:  # "no cooling" names what not to do
                            f.used.update(range(pos - 1, pos + len(phrase)))
                        pos = _phrase_at(toks, phrase, pos + 1)
                    if pos >= 0:
                        # A specific word ("cooling") beats a generic one ("set", "on").
                        key = (int(str(value) in GENERIC_VALUES), -len(phrase), pos, value, pos + len(phrase))
                        if best is None or key[:3] < best[:3]:
                            best = key
                        if key[0] and (first_generic is None or pos < first_generic[2]):
                            first_generic = key
                        spans.append(key)
            if best is not None:
                # "flip on" names "on", though "flip" alone names "toggle": a phrase that covers the word wins.
                covering = [k for k in spans if k[2] <= best[2] and k[4] >= best[4] and k[4] - k[2] > best[4] - best[2]]
                if covering:
                    best = min(covering, key=lambda k: (k[1], k[2]))
            if best is not None and first_generic is not None and not best[0] and first_generic[2] < best[2] \
                    and _names_a_level(toks, best[2], best[4]):
                # "play music at volume 50": the verb says what to do; "volume 50" is only its level.
                best = first_generic
            if best is not None:
                f.slots[name] = best[3]
                f.said[name] = " ".join(toks[best[2]:best[4]])
                f.used.update(range(best[2], best[4]))
                if spec.required and self._second_value(spec, toks, best, f):
                    f.problem = "two actions"  # "take eggs off and add butter": two requests in one clause

    def _second_value(self, spec: FieldSpec, toks: list[str], best: tuple[Any, ...], f: _Fill) -> bool:
        """Another specific value of the same enum named in the clause, not negated."""
        for value in spec.enum:
            if value == best[3] or str(value) in GENERIC_VALUES:
                continue
            for w in {str(value), str(value).replace("_", " ")} | set(ENUM_WORDS.get(str(value), ())):
                phrase = tokens(w)
                if len(phrase) < 2 and w != str(value):
                    continue  # single lexicon words ("up", "off") are too loose to split a clause on
                pos = _phrase_at(toks, phrase)
                if pos < 0 or any(i in f.used for i in range(pos, pos + len(phrase))):
                    continue
                if pos > 0 and toks[pos - 1] in NEGATIONS:
                    continue
                return True
        return False

    def _device_by_option(self, toks: list[str], quantities: list[Quantity], f: _Fill) -> str:
        """The one select device whose options the clause names ("sleep mode" -> home mode)."""
        devices = {e.canonical.lower() for e in self.linker.entries("select_devices") or self.linker.entries("devices")}
        hits = []
        for device in devices:
            options = self.options.get(device) or []
            named = any(_phrase_at(toks, tokens(o)) >= 0 and not o[:1].isdigit() for o in options)
            if named:
                hits.append(device)
        return hits[0] if len(hits) == 1 else ""

    def _apply_level_rule(self, skill: "Skill", toks: list[str], quantities: list[Quantity], f: _Fill) -> None:
        """``with_level`` in an enum field's schema: a value said with to/at is a level."""
        props = _properties(skill)
        for name, prop in props.items():
            rule = prop.get("with_level")
            if not isinstance(rule, dict) or f.slots.get(name) not in rule:
                continue
            for q in quantities:
                j = q.start - 1  # "to *about a* quarter", "at *like* 40": past the hedges to the preposition
                while j > 0 and toks[j] in _HEDGES:
                    j -= 1
                before = toks[j] if j >= 0 else ""
                if before in ("to", "at", "on") or (j > 0 and toks[j - 1] in ("to", "at")):
                    f.slots[name] = rule[f.slots[name]]
                    break

    def _check_options(self, specs: Mapping[str, FieldSpec], f: _Fill) -> None:
        device = str(f.slots.get("device", "")).lower()
        options = self.options.get(device)
        for slot in ("option_text", "option", "mode"):
            if options and slot in f.wild and not f.problem:
                value = str(f.slots[slot])
                words = [w for w in tokens(value) if w not in ("mode", "setting", "option")]
                label = next((o for o in options if tokens(o) == words), None)
                if label is None:
                    f.problem = f"option:{value}:{device}"
                else:
                    f.slots[slot] = f.said[slot] = label
                    f.wild.remove(slot)

    def _fill_options(self, specs: Mapping[str, FieldSpec], toks: list[str], quantities: list[Quantity],
                      f: _Fill) -> None:
        """A select device's option ("sleep", "55°C") from its published option list."""
        slot = next((n for n in ("option_text", "option", "mode") if n in specs and n not in f.slots), None)
        if slot is None:
            return
        device = str(f.slots.get("device", "")).lower()
        if not device and "device" in specs:
            device = self._device_by_option(toks, quantities, f)
            if device:
                f.slots["device"] = f.said["device"] = device
        options = self.options.get(device)
        if not options:
            return
        for q in quantities:
            if any(i in f.used for i in range(q.start, q.end)):
                continue
            text = f"{q.integer if q.integer is not None else q.value:g}" if isinstance(q.value, float) else str(q.value)
            unit = "°C" if any("°" in o for o in options) else ""
            label = next((o for o in options if o.lower() == (text + unit).lower()), None)
            f.used.update(range(q.start, q.end))
            if label is None:
                f.problem = f"option:{text + unit}:{device}"
                return
            f.slots[slot], f.said[slot] = label, label
            return
        named = []
        for o in options:  # the option said last is the one asked for ("set the home to away")
            pos = _phrase_at(toks, tokens(o))
            if pos >= 0 and not any(i in f.claimed for i in range(pos, pos + len(tokens(o)))):
                named.append((pos, o))
        if named:
            pos, o = max(named)
            f.slots[slot], f.said[slot] = o, o
            f.used.update(range(pos, pos + len(tokens(o))))

    # -- numbers -------------------------------------------------------------------
    def _fill_numbers(self, skill: str, specs: Mapping[str, FieldSpec], toks: list[str],
                      quantities: list[Quantity], f: _Fill) -> None:
        numeric = [s for s in specs.values() if s.kind in ("integer", "number")]
        for q in quantities:
            if any(i in f.used for i in range(q.start, q.end)):
                continue
            target = self._numeric_slot(numeric, toks, q, f)
            if target is None:
                continue
            f.slots[target.name] = q.value if target.kind == "number" else (q.integer if q.integer is not None
                                                                             else q.value)
            f.said[target.name] = " ".join(toks[q.start:q.end])
            f.used.update(range(q.start, q.end))

    def _numeric_slot(self, numeric: list[FieldSpec], toks: list[str], q: Quantity, f: _Fill) -> Optional[FieldSpec]:
        free = [s for s in numeric if s.name not in f.slots]
        if not free:
            return None
        near = {toks[i] for i in range(max(0, q.start - 3), min(len(toks), q.end + 2))}
        for s in free:  # "volume 30", "brightness to 40"
            if s.name.split("_")[0] in near:
                return s
        # A position or id ("option 3") is never a bare number's first reading.
        free = [s for s in free if not s.name.endswith("_id")]
        if not free:
            return None
        if q.unit == "°C":
            temp = [s for s in free if "temperat" in s.name or "°" in s.description]
            return temp[0] if temp else None
        if q.unit == "%":
            pct = [s for s in free if "percent" in s.description.lower() or s.maximum == 100]
            return pct[0] if pct else None
        fitting = [s for s in free if (s.minimum is None or q.value >= s.minimum - 1000)]
        if len(free) == 1:
            return free[0]
        temp = [s for s in fitting if "temperat" in s.name]
        if temp and (temp[0].maximum is None or q.value <= temp[0].maximum + 30):
            return temp[0]
        return fitting[0] if fitting else None

    # -- names -----------------------------------------------------------------------
    def _fill_names(self, skill: str, specs: Mapping[str, FieldSpec], toks: list[str], mentions: list[Mention],
                    f: _Fill, last_objects: Sequence[str], inherit: Optional[ClauseParse],
                    previous: Optional[ClauseParse] = None) -> None:
        named = [s for s in specs.values() if s.kind == "text" and s.vocabulary]
        if not named:
            self._unclaimed(skill, toks, mentions, f)
            return
        has_item = any(s.name in ("item_name", "item", "object", "object_name") for s in named)
        pending = list(mentions)
        for spec in sorted(named, key=lambda s: _slot_order(s.name)):
            vocab = self.vocab[skill][spec.name]
            role = _slot_role(spec.name, has_item)
            chosen: list[tuple[Optional[Mention], str]] = []
            # Unroled slots ("what to look at") take the most specific kind first: objects before furniture.
            ordered = pending if role else sorted(pending, key=lambda m: min(
                (vocab.index(e.key) for e in m.entries if e.key in vocab), default=99))
            excluded = self.excluded[skill][spec.name]
            for m in ordered:
                entries = [e for e in m.entries if e.key in vocab
                           and e.canonical.lower() not in excluded.get(e.key, ())]
                if spec.name == "target_location" and not entries:
                    place = self._place_of(m)
                    if place:
                        chosen.append((m, place))
                        break
                    continue
                if not entries:
                    continue
                r = _role(toks, m.start)
                if role == "with" and not _after(toks, m.start, CARRY_WORDS):
                    continue
                if role == "source" and r != "source":
                    continue
                if role == "target" and r != "target":
                    continue
                if role == "many" and r in ("source", "target") and "objects" not in {e.key for e in entries}:
                    continue
                kinds = {e.canonical for e in entries}
                if m.plural and len(kinds) > 1:
                    chosen.extend((m, e.canonical) for e in entries)
                elif len(kinds) > 1 and not any(e.canonical.lower() == m.text for e in entries):
                    # "the bowl" with two bowls: ask which, never pick one.
                    f.problem = f"ambiguous:{m.text}:{', '.join(sorted(kinds))}"
                    return
                else:
                    chosen.append((m, _prefer(entries, vocab)))
                if role != "many":
                    break
            if not chosen and any(k.endswith("devices") for k in vocab):
                chosen = self._device_of_place(pending, vocab, toks)
            if not chosen and _has_pronoun(toks):
                if role == "many" and last_objects:
                    chosen = [(None, o) for o in last_objects]
                elif role == "with" and last_objects and any(
                        t in ("it", "them") and i and toks[i - 1] in CARRY_WORDS for i, t in enumerate(toks)):
                    chosen = [(None, last_objects[-1])]  # "put the sponge on your tray, then bring *it* to ..."
                elif previous is not None and previous.matches and spec.name in previous.matches[-1].slots and \
                        previous.skill.name == skill:
                    chosen = [(None, str(previous.matches[-1].slots[spec.name]))]
            if not chosen:
                if _has_pronoun(toks) and previous is None and not last_objects and spec.name in (
                        "device", "item_name", "target", "target_location", "item", "object"):
                    f.problem = "missing: " + spec.name  # "turn it on": it is nothing said yet
                    return
                continue
            values = list(dict.fromkeys(v for _, v in chosen))
            for m, _ in chosen:
                if m is not None:
                    f.used.update(range(m.start, m.end))
                    f.claimed.update(range(m.start, m.end))
                    if m in pending:
                        pending.remove(m)
            f.slots[spec.name] = values[0]
            f.said[spec.name] = values[0]
            if len(values) > 1:
                f.instances, f.instance_slot = values, spec.name
        self._unclaimed(skill, toks, pending, f)

    def _device_of_place(self, pending: Sequence[Mention], vocab: Sequence[str],
                         toks: list[str]) -> list[tuple[Optional[Mention], str]]:
        """"it's too dark in the living room" -> the living room light: the one device of
        the slot's kind named after a place the clause mentions."""
        for m in pending:
            place = next((e.canonical for e in m.entries if e.key in ("places", "furniture")), "")
            if not place:
                continue
            devices = [e.canonical for key in vocab for e in self.linker.entries(key)
                       if e.canonical.lower().startswith(place.lower() + " ")]
            if len(set(devices)) == 1:
                return [(m, devices[0])]
        return []

    def _unclaimed(self, skill: str, toks: list[str], pending: Sequence[Mention], f: _Fill) -> None:
        """A device the skill itself controls may be named ("turn the speaker down");
        any other name no slot took is left unexplained (it belongs to another call)."""
        cue = self.index.cue_words.get(skill, set())
        kinds = {k for v in self.vocab.get(skill, {}).values() for k in v}
        for m in pending:
            controls = getattr(self.registry.get(skill), "controls", "")
            if controls and controls in m.keys:
                f.used.update(range(m.start, m.end))  # the device the skill drives ("the speaker")
            elif m.keys & kinds & {"places", "furniture", "containers"} and _locative(toks, m.start) and \
                    _reads_only(self.registry.get(skill)):
                f.used.update(range(m.start, m.end))  # "is the umbrella *by the front door*": where to look
            elif not (m.keys & kinds) and not any(k.endswith("devices") for k in m.keys) and \
                    all(t in cue for t in toks[m.start:m.end]):
                f.used.update(range(m.start, m.end))  # "do I need an *umbrella*": the skill's own word
            else:
                f.unclaimed.update(range(m.start, m.end))

    def _place_of(self, m: Mention) -> str:
        for e in m.entries:
            if e.key == "places":
                return e.canonical
        for e in m.entries:
            place = self.located.get(e.canonical)
            if place:
                return place
        return ""

    # -- free text -------------------------------------------------------------------
    def _fill_time(self, specs: Mapping[str, FieldSpec], toks: list[str], f: _Fill) -> None:
        """Day words and ISO dates belong to time-like slots, and only they do."""
        for spec in specs.values():
            if spec.name not in TIME_SLOTS or spec.name in f.slots or spec.kind != "text":
                continue
            for w in DAY_WORDS:
                pos = _phrase_at(toks, tokens(w))
                if pos >= 0 and not any(i in f.used for i in range(pos, pos + len(tokens(w)))):
                    f.slots[spec.name] = w if w not in ("tonight", "now") else "today"
                    f.used.update(range(pos, pos + len(tokens(w))))
                    break
            date = next((i for i, t in enumerate(toks) if re.fullmatch(r"\d{4}", t) and i not in f.used), None)
            if spec.name not in f.slots and date is not None:
                m = re.fullmatch(r"\d{4}-\d{1,2}-\d{1,2}", "-".join(toks[date:date + 3]))
                if m:
                    f.slots[spec.name] = m.group(0)
                    f.used.update(range(date, date + 3))
            if spec.name not in f.slots:
                # "March 14, 2026", "from April 1st to April 3rd 2026": the first date starts, the second ends.
                dates = _calendar_dates(toks)
                at = 1 if spec.name == "end" else 0
                if len(dates) > at and not set(dates[at][1]) & f.used:
                    f.slots[spec.name] = dates[at][0]
                    f.used.update(dates[at][1])

    def _fill_free_text(self, skill: str, specs: Mapping[str, FieldSpec], toks: list[str], f: _Fill,
                        cue: set[str]) -> None:
        free = [s for s in specs.values() if s.kind == "text" and not s.vocabulary and s.name not in f.slots
                and s.name not in TIME_SLOTS]
        if not free:
            return
        free = [s for s in free if s.name not in f.slots]
        if not free:
            return
        # Words no other slot explains, in order: the value of the free-text slot(s).
        content = [i for i, t in enumerate(toks) if i not in f.used and t not in FILLERS]
        # Trim the skill's own words and function words from both ends.
        def trim(idx: list[int], own: set[str] = cue, keep: frozenset[str] = frozenset()) -> list[int]:
            while idx and toks[idx[0]] not in keep and (toks[idx[0]] in STOPWORDS or toks[idx[0]] in own):
                idx = idx[1:]
            while idx and (toks[idx[-1]] in STOPWORDS or toks[idx[-1]] in own):
                idx = idx[:-1]
            return idx

        known = self.index.known_words.get(skill, set())
        quoted = self._quoted_span(toks, content)
        for spec in sorted(free, key=lambda s: (s.name not in OPEN_TEXT, 0 if s.name in FREE_TEXT_MARKERS else 1)):
            span: list[int] = []
            from_quote = bool(quoted) and spec.name in OPEN_TEXT
            pattern = _properties(self.registry.get(skill)).get(spec.name, {}).get("pattern")
            if from_quote:
                span, quoted = quoted, []  # said outright: nothing need introduce it
            elif pattern and " " not in pattern and "\\s" not in pattern:
                # A code ("JD014600003828172"): one token that fits the schema's pattern and has a digit.
                span = [i for i in content if any(c.isdigit() for c in toks[i]) and re.fullmatch(pattern, toks[i])][:1]
            elif spec.name not in OPEN_TEXT:
                # A closed slot takes only a value its description names ("white noise", "tech").
                for value in sorted(_quoted(spec.description), key=len, reverse=True):
                    pos = _phrase_at(toks, tokens(value))
                    width = len(tokens(value))
                    if pos >= 0 and all(i in content for i in range(pos, pos + width)):
                        span = list(range(pos, pos + width))
                        break
            else:
                markers = self.index.markers(skill, spec.name)
                opens = [x for x in free if x.name in OPEN_TEXT and x.name not in f.slots]
                # A marker may be a word another slot took ("add" is also the action of "add butter").
                if markers and (len(opens) > 1 or not spec.required or any(t in markers for t in toks)):
                    for i in range(len(toks)):
                        if toks[i] in markers and (i in content or i + 1 in content):
                            run = []
                            for j in (j for j in content if j > i):
                                if run and j != run[-1] + 1:
                                    break
                                run.append(j)
                            # A name keeps the skill's own head noun: "the kitchen robot".
                            span = trim(run, set() if spec.name in HEADED_NAMES else cue,
                                        STATEMENT_HEADS if spec.name in STATEMENTS else frozenset())
                            if span and spec.name in ("location", "timezone"):  # a place is no day or number
                                span = [j for j in span if toks[j] not in DAY_WORDS and toks[j] not in STOPWORDS
                                        and not _is_number_word(toks[j]) and toks[j] != "%"]
                            if span:
                                break
                else:
                    span = trim(content, cue, STATEMENT_HEADS if spec.name in STATEMENTS else frozenset())
            if span and not from_quote and spec.name in OPEN_TEXT and \
                    not self._introduced(skill, spec.name, toks, span[0]):
                span = []  # "grab the watering can" is not a checklist name: nothing of the skill leads to it
            if span and not from_quote and spec.name in ("name", "title") and all(toks[i] in _NOT_A_NAME for i in span):
                span = []  # "the *whole* list" says how much of a list, not which one
            if span:
                lo, hi = span[0], span[-1]
                words = toks[lo:hi + 1]
                f.slots[spec.name] = " ".join(words)
                f.said[spec.name] = " ".join(words)
                f.wild.append(spec.name)
                f.used.update(range(lo, hi + 1))
                content = [i for i in content if i < lo or i > hi]

    def _fill_there(self, specs: Mapping[str, FieldSpec], toks: list[str], f: _Fill,
                    previous: Optional[ClauseParse]) -> None:
        """ "What's the time in Shanghai, and the weather *there*?": the place the clause
        before named fills this clause's place."""
        if "there" not in toks or toks.index("there") in f.used:
            return
        place = "" if previous is None else next(
            (str(m.slots[k]) for m in previous.matches for k in PLACE_SLOTS if m.slots.get(k)), "")
        open_places = [n for n in specs if n in PLACE_SLOTS and n not in f.slots]
        at = toks.index("there")
        be = ("is", "are", "was", "were")
        existential = (at + 1 < len(toks) and toks[at + 1] in be + ("a", "an", "any", "some", "anything")) or (
            at > 0 and toks[at - 1] in be and (at == 1 or toks[at - 2] in QUESTION_OPENERS))  # "is there a ..."
        if not place and open_places and not existential:
            # "what time is it there" with no place said before: ask where, do not answer for here.
            f.problem = f.problem or f"missing: {open_places[0]}"
            return
        if place and open_places:
            f.slots[open_places[0]] = place
            f.said[open_places[0]] = "there"
            f.used.add(at)

    def _quoted_span(self, toks: list[str], content: list[int]) -> list[int]:
        """The positions of the clause's first quoted span, when no other slot took its words."""
        for quote in self._quotes:
            pos = _phrase_at(toks, quote)
            span = list(range(pos, pos + len(quote))) if pos >= 0 else []
            if span and all(i in content for i in span):
                return span
        return []

    def _introduced(self, skill: str, name: str, toks: list[str], start: int) -> bool:
        own = cue_only(self.index, skill) | set(self.index.markers(skill, name)) | INFO_VERBS
        if any(t in own for t in toks[:start]):
            return True
        # "what's on my bedtime routine?": a question to a lookup introduces its topic.
        return bool(toks) and toks[0] in QUESTION_OPENERS and _reads_only(self.registry.get(skill))

    def _fill_from_exemplar(self, specs: Mapping[str, FieldSpec], f: _Fill,
                            nearest: list[tuple[float, Exemplar]], toks: list[str]) -> None:
        days = [w for w in DAY_WORDS if _phrase_at(toks, tokens(w)) >= 0]
        numbered = bool(find_quantities(toks))
        # Prefer exemplars shaped like the clause (with a number or without).
        ordered = sorted(nearest[:6], key=lambda p: (bool(find_quantities(tokens(p[1].text))) != numbered, -p[0]))
        for rank, (sim, ex) in enumerate(ordered[:3]):
            applied = False
            for name, value in ex.fixed.items():
                if name in f.slots or name not in specs:
                    continue
                if not specs[name].required and sim < 0.7 and ex.weight < 1.0 and rank > 0:
                    continue  # a template's optional value ("category") only when it says nearly the same
                if isinstance(value, str) and days:  # "rain today" said of tomorrow is "rain tomorrow"
                    for d in ("today", "tomorrow"):
                        if d in value.split() and days[0] in ("today", "tomorrow") and days[0] != d:
                            value = value.replace(d, days[0])
                f.slots[name] = value
                f.said[name] = str(value)
                f.from_exemplar.add(name)
                f.exemplar_sim = max(f.exemplar_sim, sim)
                applied = True
            if applied:
                break


def cue_only(index: MeaningIndex, skill: str) -> set[str]:
    """The skill's own content words: its cue words minus function words and
    the placeholder of template readings (cached on the index)."""
    words = index._cue_only.get(skill)
    if words is None:
        words = {w for w in index.cue_words.get(skill, set()) if w not in STOPWORDS and w not in DETERMINERS
                 and w != MASK and not _is_number_word(w)}
        index._cue_only[skill] = words
    return words


def parse_has_verb(toks: Sequence[str], index: MeaningIndex, skill: str) -> bool:
    """Whether a clause has words of its own beyond names (then it is not an ellipsis)."""
    cue = index.cue_words.get(skill, set())
    return any(t in cue and t not in STOPWORDS and t not in DETERMINERS for t in toks[:2])


_PROPS: "weakref.WeakKeyDictionary[type, dict[str, Any]]" = weakref.WeakKeyDictionary()


def _open_if_unnamed(spec: FieldSpec, world: Mapping[str, Sequence[str]]) -> FieldSpec:
    if spec.kind != "text" or not spec.vocabulary:
        return spec
    if any(world.get(key) for key in resolve_vocabulary(spec.vocabulary, world)):
        return spec
    return replace(spec, vocabulary=())


_MONTHS = {m: i + 1 for i, m in enumerate(
    "january february march april may june july august september october november december".split())}
_MONTHS.update({m[:3]: i for m, i in list(_MONTHS.items())})
_MONTHS["sept"] = 9


def _calendar_dates(toks: Sequence[str]) -> list[tuple[str, list[int]]]:
    """Dates named by month and day, with a year said once for all of them ("April 1st
    to April 3rd 2026"): ISO strings and the tokens they use. No year, no date: the
    planner does not guess which year a person means."""
    found: list[tuple[int, int, Optional[int], list[int]]] = []  # month, day, year, tokens
    i = 0
    while i < len(toks):
        t = toks[i]
        month = _MONTHS.get(t) if t != "may" or (i + 1 < len(toks) and re.fullmatch(r"\d{1,2}(?:st|nd|rd|th)?", toks[i + 1])) \
            else None
        if month is None:
            i += 1
            continue
        day_at = i + 1 if i + 1 < len(toks) and re.fullmatch(r"\d{1,2}(?:st|nd|rd|th)?", toks[i + 1]) else None
        if day_at is None and i >= 1 and re.fullmatch(r"\d{1,2}(?:st|nd|rd|th)?", toks[i - 1]):
            day_at = i - 1  # "14 March 2026"
        if day_at is None:
            i += 1
            continue
        day = int(re.match(r"\d+", toks[day_at]).group(0))  # type: ignore[union-attr]
        used = sorted({i, day_at})
        year = None
        nxt = max(used) + 1
        if nxt < len(toks) and re.fullmatch(r"(?:19|20)\d{2}", toks[nxt]):
            year = int(toks[nxt])
            used.append(nxt)
        if 1 <= day <= 31:
            found.append((month, day, year, used))
        i = max(used) + 1
    years = [y for _, _, y, _ in found if y is not None]
    out = []
    for month, day, year, used in found:
        year = year or (years[-1] if years else None)
        if year is not None:
            out.append((f"{year:04d}-{month:02d}-{day:02d}", used))
    return out


def _properties(skill: "Skill") -> dict[str, Any]:
    """The JSON-schema properties of a skill's parameters, cached per parameter model
    (two registries may hold different skills of one name)."""
    props = _PROPS.get(skill.Params)
    if props is None:
        props = dict(skill.Params.model_json_schema().get("properties") or {})
        _PROPS[skill.Params] = props
    return props


def _reads_only(skill: "Skill") -> bool:
    from .report import is_informational

    return is_informational(skill)


def _head_noun(previous: "ClauseParse") -> str:
    for m in previous.matches:
        for slot in ("device", "entity_id", "item_name", "target", "target_location"):
            value = str(m.slots.get(slot) or "")
            if value:
                return value.split()[-1]
    return ""


def _after(toks: Sequence[str], start: int, words: Sequence[str]) -> bool:
    j = start - 1
    while j >= 0 and toks[j] in DETERMINERS:
        j -= 1
    return j >= 0 and toks[j] in words


#: Words before what the robot carries ("bring the cup", "carry it").
CARRY_WORDS = ("with", "carrying", "bring", "take", "carry", "deliver")
_LOCATIVE = frozenset("on in at by near under behind beside inside next around of".split())


def _locative(toks: Sequence[str], start: int) -> bool:
    j = start - 1
    while j >= 0 and toks[j] in DETERMINERS:
        j -= 1
    return j >= 0 and toks[j] in _LOCATIVE


#: Request verbs any lookup can take ("check the news", "pull up my calendar").
INFO_VERBS = frozenset("check show give tell read find fetch pull bring display open see get list".split())
#: Words after which "2" or "4" stays a number ("at 2 the ..." is rare; "set it to 2" keeps it).
_NUMBER_LEADS = frozenset("to at by than of about around volume brightness number option level is was".split())
#: Texting shorthand and the commonest typos that fuzzy matching cannot catch (too short).
TEXTING = {"u": "you", "ur": "your", "teh": "the", "pls": "please", "plz": "please", "tmrw": "tomorrow",
           "tmr": "tomorrow", "2moro": "tomorrow", "tmoro": "tomorrow", "thx": "thanks", "lite": "light",
           "temp": "temperature", "r": "are", "wanna": "want to", "gonna": "going to", "abt": "about",
           "rn": "now", "asap": "now", "w": "with", "n": "and", "hw": "how", "wat": "what", "wut": "what"}


def _stem(word: str) -> str:
    """A crude English stem, enough for "rainy"/"raining"/"rain" and "scheduled"/"schedule"."""
    for suffix in ("ing", "ed", "es", "y", "s", "d"):
        if len(word) > len(suffix) + 2 and word.endswith(suffix):
            word = word[: -len(suffix)]
            break
    return word[:-1] if len(word) > 4 and word.endswith("e") else word


def _osa(a: str, b: str) -> int:
    try:
        from rapidfuzz.distance import OSA

        return int(OSA.distance(a, b))
    except ImportError:  # pragma: no cover - rapidfuzz is in the nlu extra
        import difflib

        return 0 if a == b else max(len(a), len(b)) - int(difflib.SequenceMatcher(None, a, b).ratio() * max(
            len(a), len(b)))


def _fuzz(a: str, b: str) -> float:
    try:
        from rapidfuzz import fuzz

        return float(fuzz.ratio(a, b))
    except ImportError:  # pragma: no cover
        import difflib

        return 100.0 * difflib.SequenceMatcher(None, a, b).ratio()


#: Words that say how much or which of a thing, never its name ("the whole list", "the same one").
_NOT_A_NAME = frozenset("whole entire full complete same other current usual new old latest last".split())
#: Words between a preposition and a number that only hedge it ("to about 40", "at like a quarter").
_HEDGES = frozenset("a an about around roughly approximately like maybe say just only exactly".split())

#: A span in quotes: after the start, a space or a bracket, before the end, a space or punctuation
#: (so the apostrophes of "don't" and "Sam's" quote nothing).
_QUOTED = re.compile(r"(?:^|(?<=[\s(]))'([^']{2,80}?)'(?=$|[\s,.!?;:)])")


def _quoted(text: str) -> list[str]:
    # Quoted examples start after a space or bracket, so "option's" is no quote.
    return [q.strip() for q in re.findall(r"(?:(?<=\s)|(?<=\())'([^']{1,40})'", text or "") if q.strip()]


def _pairs(entries: Sequence[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for e in entries:
        if "=" in e:
            k, v = e.split("=", 1)
            out[k.strip().lower()] = v.strip()
    return out


def _slot_order(name: str) -> int:
    return {"item_name": 0, "item": 0, "object": 0, "object_name": 0, "source": 1, "target": 2}.get(name, 3)


def _slot_role(name: str, has_item: bool) -> str:
    if name == "source":
        return "source"
    if name == "target" and has_item:
        return "target"
    if name in ("item_name", "item", "object", "object_name"):
        return "many"
    if name.startswith("with_"):
        return "with"  # "go to the kitchen *with* the cup": carried, not looked for
    return ""


def _prefer(entries: Sequence[Any], vocabulary: Sequence[str]) -> str:
    for key in vocabulary:
        for e in entries:
            if e.key == key:
                return str(e.canonical)
    return str(entries[0].canonical)


def _has_pronoun(toks: Sequence[str]) -> bool:
    return any(t in ("it", "them", "those", "these", "both") for t in toks)


_NUMBER_WORDS = frozenset("""zero one two three four five six seven eight nine ten eleven twelve thirteen fourteen
fifteen sixteen seventeen eighteen nineteen twenty thirty forty fifty sixty seventy eighty ninety hundred
percent degrees degree celsius % °""".split())


def _is_number_word(t: str) -> bool:
    return t in _NUMBER_WORDS or bool(re.fullmatch(r"\d+(?:[.,]\d+)?", t))


def _span_text(toks: Sequence[str], idx: Sequence[int]) -> str:
    lo, hi = idx[0], idx[-1]
    # Show the unknown word with the noun it modifies ("garage light").
    while hi + 1 < len(toks) and toks[hi + 1] not in STOPWORDS and hi + 1 - lo < 3:
        hi += 1
    return " ".join(toks[lo:hi + 1])
