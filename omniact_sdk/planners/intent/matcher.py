"""Sentence templates (hassil syntax) of every skill compiled into one matcher,
with slot lists built from the parameter schemas and the world's names.

A template may end with fixed values after a top-level ``|``:
``"turn off [the] {device}|action=off"``. A slot ``{name}`` fills the
parameter ``name``; ``{places:target}`` fills ``target`` from the world list
``places``. Slots that are not parameters are kept as context (for the report).
"""

from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Optional, Sequence, Union

from ...nlu.entities import plural  # noqa: F401  (re-exported: the planner's instance expansion uses it)
from ..world import names_of
from .clauses import Atom, join_atoms
from .fields import FieldSpec, has_devices, offered_entries, resolve_vocabulary, skill_fields, vocabulary_for
from .text import canonical_template_units, canonical_units

if TYPE_CHECKING:
    from ...skills import Skill, SkillRegistry

log = logging.getLogger("omniact.planners.intent")

REPORT_INTENT = "__report__"
#: Clauses that ask for the final report; matched before any skill template.
REPORT_SENTENCES: tuple[str, ...] = (
    "[and] report [back] [the] (result|results|outcome|findings|status) [back] [to me]",
    "[and] report [back] [to me]",
    "[and] (tell|let) me [know] [the] (result|results|outcome|what you (found|find|saw|see)|how it went)",
    "[and] (tell|let) me [know]",
    "[and] give me [a] (report|summary|update)",
    "[and] (report|tell me) (what you (found|saw|see)|whether it is there|if it is there)",
)

_SLOT = re.compile(r"\{([A-Za-z_]\w*)(?::([A-Za-z_]\w*))?\}")
_FIXED = re.compile(r"^\s*\w+\s*=.*$")
_PAIR = re.compile(r"(\w+)\s*=\s*(.*?)\s*(?=(?:[,\s]+\w+\s*=)|$)")


def split_fixed(template: str) -> tuple[str, dict[str, Any]]:
    """``"turn off [the] {device}|action=off"`` -> (``"turn off [the] {device}"``, ``{"action": "off"}``)."""
    depth = 0
    cut = -1
    for i, ch in enumerate(template):
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == "|" and depth == 0 and _FIXED.match(template[i + 1:]):
            cut = i
            break
    if cut < 0:
        return template.strip(), {}
    fixed = {k: parse_value(v.strip().rstrip(",")) for k, v in _PAIR.findall(template[cut + 1:])}
    return template[:cut].strip(), fixed


def parse_value(text: str) -> Any:
    t = text.strip().strip("'\"")
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    if low in ("none", "null"):
        return None if low == "null" else "none"
    try:
        return int(t)
    except ValueError:
        pass
    try:
        return float(t)
    except ValueError:
        return t



@dataclass
class ClauseMatch:
    """A clause matched to a skill (or to the report request)."""

    text: str
    skill: Optional["Skill"]
    slots: dict[str, Any] = field(default_factory=dict)  # slot name -> value (canonical names, numbers)
    slot_text: dict[str, str] = field(default_factory=dict)  # slot name -> the words said
    wildcards: tuple[str, ...] = ()
    template: str = ""

    @property
    def is_report(self) -> bool:
        return self.skill is None


@dataclass
class Unmatched:
    """A clause no template covers, with the question to ask about it."""

    text: str
    question: str


Segment = Union[ClauseMatch, Unmatched]


class IntentMatcher:
    """Matches clauses against every skill's templates, given the world's names."""

    def __init__(self, registry: "SkillRegistry", world: Mapping[str, Sequence[str]], *,
                 report_sentences: Sequence[str] = REPORT_SENTENCES, skip_words: Sequence[str] = ("please",)) -> None:
        from hassil import Intents  # the reference matcher; pure Python

        self.registry = registry
        self.world = {k: list(v) for k, v in world.items()}
        self.skip_words = list(skip_words)
        self.problems: list[str] = []
        self.fields: dict[str, dict[str, FieldSpec]] = {}
        self._lists: dict[str, Any] = {}
        self._list_meta: dict[str, tuple[str, str]] = {}  # list name -> (skill, slot)
        intents: dict[str, Any] = {}
        for skill in registry:
            specs = skill_fields(skill)
            self.fields[skill.name] = specs
            if not has_devices(specs, self.world):
                continue  # a plug's templates with no plug here would switch "the only one", which is none
            data = []
            for raw in skill.sentences:
                sentence, fixed = split_fixed(raw)
                unknown = [k for k in fixed if k not in specs]
                if unknown:
                    self.problems.append(f"{skill.name}: template {raw!r} fixes unknown parameter(s) {unknown}")
                    continue
                sentence = self._rewrite_slots(skill.name, sentence, specs)
                data.append({"sentences": [canonical_template_units(sentence)], "slots": fixed})
            if data:
                intents[skill.name] = {"data": data}
        intents[REPORT_INTENT] = {"data": [{"sentences": list(report_sentences)}]}
        self._intents = self._compile(Intents, intents)
        self._report = Intents.from_dict({"language": "en", "intents": {REPORT_INTENT: intents[REPORT_INTENT]}})

    def _compile(self, intents_cls: Any, intents: dict[str, Any]) -> Any:
        try:
            return intents_cls.from_dict({"language": "en", "intents": intents})
        except Exception:
            pass
        # One bad template must not disable every skill: compile one by one, drop the broken ones.
        good: dict[str, Any] = {}
        for name, body in intents.items():
            kept = []
            for block in body["data"]:
                try:
                    intents_cls.from_dict({"language": "en", "intents": {name: {"data": [block]}}})
                    kept.append(block)
                except Exception as exc:
                    self.problems.append(f"{name}: template {block['sentences'][0]!r} does not parse: {exc}")
            if kept:
                good[name] = {"data": kept}
        for problem in self.problems:
            log.warning("intent planner: %s", problem)
        return intents_cls.from_dict({"language": "en", "intents": good})

    # -- slot lists --------------------------------------------------------
    def _rewrite_slots(self, skill: str, sentence: str, specs: dict[str, FieldSpec]) -> str:
        def repl(m: re.Match[str]) -> str:
            first, second = m.group(1), m.group(2)
            slot, vocab = (second, (first,)) if second else (first, None)
            spec = specs.get(slot)
            if vocab is None:
                vocab = spec.vocabulary if spec is not None else vocabulary_for(slot)
            list_name = f"{skill}__{slot}" + (f"__{first}" if second else "")
            if list_name not in self._lists:
                self._lists[list_name] = self._slot_list(spec, vocab)
                self._list_meta[list_name] = (skill, slot)
            return "{" + list_name + ":" + slot + "}"

        return _SLOT.sub(repl, sentence)

    def _slot_list(self, spec: Optional[FieldSpec], vocab: Iterable[str]) -> Any:
        from hassil import RangeSlotList, TextSlotList, WildcardSlotList

        if spec is not None and spec.kind == "enum":
            pairs = []
            for value in spec.enum:
                text = str(value)
                for variant in {text, text.replace("_", " "), text.lower(), text.replace("_", " ").lower()}:
                    pairs.append((variant, value))
            return TextSlotList.from_tuples(pairs, allow_template=False)
        if spec is not None and spec.kind in ("integer", "number"):
            # Wider than the schema on purpose: an out-of-range value should reach
            # validation and come back as a question, not fall through to another skill.
            start = min(0, int(spec.minimum)) if spec.minimum is not None else 0
            stop = max(1000, int(spec.maximum)) if spec.maximum is not None else 1000
            return RangeSlotList(name=None, start=start, stop=stop)
        if spec is not None and spec.kind == "boolean":
            return TextSlotList.from_tuples([("yes", True), ("true", True), ("on", True), ("no", False),
                                             ("false", False), ("off", False)], allow_template=False)
        pairs = []
        for _, entry in offered_entries(tuple(vocab), self.world):
            names = names_of(entry)
            for name in names:
                low = name.lower()
                pairs.append((low, names[0]))
                pairs.append((plural(low), names[0]))
        if spec is not None and spec.name == "with_item":
            pairs.append(("nothing", "none"))
            pairs.append(("none", "none"))
        if not pairs:
            return WildcardSlotList(name=None)
        return TextSlotList.from_tuples(pairs, allow_template=False)

    @property
    def intents(self) -> Any:
        """The compiled hassil intents (skills and the report request)."""
        return self._intents

    @property
    def slot_lists(self) -> dict[str, Any]:
        return dict(self._lists)

    def known_names(self, skill: str, slot: str) -> list[str]:
        spec = self.fields.get(skill, {}).get(slot)
        vocab = spec.vocabulary if spec is not None else vocabulary_for(slot)
        return [names_of(e)[0] for key in resolve_vocabulary(tuple(vocab), self.world)
                for e in self.world.get(key, []) if names_of(e)]

    # -- matching ----------------------------------------------------------
    def match(self, text: str) -> Optional[ClauseMatch]:
        """The best template match for one clause, or None."""
        from hassil import recognize_best

        t = canonical_units(text)
        report = recognize_best(t, self._report, skip_words=self.skip_words)
        if report is not None:
            return ClauseMatch(text=text, skill=None, template=REPORT_INTENT)
        result = recognize_best(t, self._intents, slot_lists=self._lists, skip_words=self.skip_words)
        if result is None or result.intent.name == REPORT_INTENT:
            return None
        skill = self.registry.get(result.intent.name)
        slots = {name: ent.value for name, ent in result.entities.items()}
        said = {name: ent.text for name, ent in result.entities.items() if ent.text}
        wild = tuple(name for name, ent in result.entities.items() if ent.is_wildcard)
        template = result.intent_sentence.text if result.intent_sentence is not None else ""
        return ClauseMatch(text=text, skill=skill, slots=slots, slot_text=said, wildcards=wild, template=template)

    def question_for(self, text: str) -> str:
        """A clear question about a clause that matched nothing."""
        from hassil import recognize_best

        result = recognize_best(canonical_units(text), self._intents, slot_lists=self._lists,
                                skip_words=self.skip_words, allow_unmatched_entities=True)
        if result is not None and result.unmatched_entities and result.intent.name != REPORT_INTENT:
            name, ent = next(iter(result.unmatched_entities.items()))
            said = getattr(ent, "text", "").strip() or "that"
            known = self.known_names(result.intent.name, name)
            shown = ", ".join(known[:12]) + (", ..." if len(known) > 12 else "")
            kind = name.replace("_", " ")
            hint = f" I know: {shown}." if known else ""
            return (f"In \"{text}\", I don't know the {kind} \"{said}\".{hint} "
                    f"Which {kind} do you mean?")
        return (f"I did not understand \"{text}\". Could you rephrase it? "
                f"I can: {self.capabilities()}.")

    def capabilities(self) -> str:
        """A short list of what the templates cover, for questions."""
        labels = [s.name.replace("_", " ") for s in self.registry
                  if s.sentences and has_devices(self.fields.get(s.name, {}), self.world)]
        return ", ".join(labels) if labels else "nothing (no skill has sentence templates)"

    # -- segmentation ------------------------------------------------------
    def _split_words(self, text: str, *, max_words: int = 40) -> Optional[list[ClauseMatch]]:
        """Cover a clause-less run of words ("go to the kitchen turn on the light")
        with template matches, fewest pieces first; None if no full cover exists."""
        words = text.split()
        n = len(words)
        if n < 4 or n > max_words:
            return None
        best: list[Optional[tuple[float, list[ClauseMatch]]]] = [None] * (n + 1)
        best[n] = (0.0, [])
        for i in range(n - 2, -1, -1):
            for j in range(i + 2, n + 1):
                rest = best[j]
                if rest is None or (i == 0 and j == n):
                    continue
                m = self.match(" ".join(words[i:j]))
                if m is None:
                    continue
                cost = 1.0 + 0.01 * len(m.wildcards) + rest[0]
                if best[i] is None or cost < best[i][0]:  # type: ignore[index]
                    best[i] = (cost, [m] + rest[1])
        return best[0][1] if best[0] is not None else None

    def segment(self, atoms: Sequence[Atom], *, max_join: int = 4) -> list[Segment]:
        """Group atoms into clauses: as few as possible, no wildcard swallowing a
        clause that matches on its own, every unmatched atom asked about."""
        n = len(atoms)
        best: list[Optional[tuple[float, list[Segment]]]] = [None] * (n + 1)
        best[n] = (0.0, [])
        cache: dict[tuple[int, int], Optional[ClauseMatch]] = {}
        for i in range(n - 1, -1, -1):
            options: list[tuple[float, list[Segment]]] = []
            for j in range(i + 1, min(n, i + max_join) + 1):
                key = (i, j)
                if key not in cache:
                    cache[key] = self.match(join_atoms(list(atoms[i:j])))
                m = cache[key]
                rest = best[j]
                assert rest is not None
                if m is not None and m.wildcards and j - i > 1 and any(
                        a.connector not in ("and", "") for a in atoms[i + 1:j]):
                    m = None  # free text may contain "and" ("salt and pepper"), not a comma or "then"
                if m is not None:
                    cost = 1.0 + 0.01 * len(m.wildcards)
                    if m.wildcards and j - i > 1:
                        cost += 1.5 * (j - i - 1)  # a wildcard reaching over a connector
                    options.append((cost + rest[0], [m] + rest[1]))
                elif j == i + 1:
                    pieces = self._split_words(atoms[i].text)
                    if pieces is not None:  # unpunctuated speech: clauses run together
                        options.append((len(pieces) + 0.5 + rest[0], list(pieces) + rest[1]))
                    else:
                        options.append((100.0 + rest[0], [Unmatched(atoms[i].text, "")] + rest[1]))
            best[i] = min(options, key=lambda o: o[0])
        assert best[0] is not None
        out: list[Segment] = []
        for seg in best[0][1]:
            if isinstance(seg, Unmatched):
                seg = Unmatched(seg.text, self.question_for(seg.text))
            out.append(seg)
        return out
