"""A JSGF grammar for the recognizer, built from the same sentence templates
and world names the intent planner matches: recognition is biased to what the
planner can act on. Free-text slots accept only the extra phrases given
(sentences with free text and no phrases are left out)."""

from __future__ import annotations

import re
from typing import Any, Callable, Iterable, Optional, Sequence

from ..planners.intent.matcher import IntentMatcher

CONNECTORS = ("and", "then", "and then", "after that", "and after that", "and finally", "finally")
FILLERS = ("please", "can you", "could you")
# 0-100 spoken, finite (a loop over number words makes the search graph explode).
_NUMBER_RULE = ("( zero | one | two | three | four | five | six | seven | eight | nine | ten | eleven | twelve "
                "| thirteen | fourteen | fifteen | sixteen | seventeen | eighteen | nineteen "
                "| ( twenty | thirty | forty | fifty | sixty | seventy | eighty | ninety ) "
                "[ one | two | three | four | five | six | seven | eight | nine ] | one hundred )")
_TOKEN = re.compile(r"[a-z][a-z']*|%|°c|°|\d+")


class GrammarBuilder:
    """``known(word)`` says whether the recognizer's dictionary has a word;
    ``compound(word)`` may add an unknown word (e.g. "pillbox" as "pill"+"box")
    and returns whether it did."""

    def __init__(self, matcher: IntentMatcher, known: Callable[[str], bool],
                 compound: Optional[Callable[[str], bool]] = None, phrases: Sequence[str] = ()) -> None:
        self.matcher = matcher
        self._known = known
        self._compound = compound
        self.phrases = list(phrases)
        self._rules: dict[str, str] = {}
        self._list_rules: dict[str, Optional[str]] = {}
        self.vocabulary: set[str] = set()
        self.dropped: set[str] = set()  # words the dictionary lacks (their alternatives are left out)

    # -- words -------------------------------------------------------------
    def word(self, token: str) -> Optional[str]:
        """The dictionary word for a template token, "" for silent tokens, None if unknown."""
        if token.startswith("'"):
            return ""
        if token == "%":
            return "percent"
        if token in ("°c", "°"):
            return "degrees"
        if token.isdigit():
            return None
        if self._known(token) or (self._compound is not None and self._compound(token)):
            self.vocabulary.add(token)
            return token
        self.dropped.add(token)
        return None

    def words(self, text: str) -> Optional[str]:
        out = []
        for token in _TOKEN.findall(text.lower().replace("-", " ")):
            w = self.word(token)
            if w is None:
                return None
            if w:
                out.append(w)
        return " ".join(out)

    # -- expressions -------------------------------------------------------
    def expression(self, e: Any) -> Optional[str]:
        from hassil.expression import Alternative, Group, ListReference, Permutation, TextChunk

        if isinstance(e, TextChunk):
            return self.words(e.text)
        if isinstance(e, ListReference):
            return self.list_rule(e.list_name)
        if isinstance(e, Alternative):
            parts = [self.expression(i) for i in e.items]
            ok = [p for p in parts if p is not None]
            optional = e.is_optional or any(p == "" for p in ok)
            body = sorted({p for p in ok if p})
            if not body:
                return "" if optional else None
            inner = " | ".join(body)
            return f"[ {inner} ]" if optional else f"( {inner} )"
        if isinstance(e, (Group, Permutation)):
            parts = [self.expression(i) for i in e.items]
            if any(p is None for p in parts):
                return None
            return " ".join(p for p in parts if p)  # type: ignore[misc]
        return None  # rule references and anything new: leave the sentence out

    def list_rule(self, name: str) -> Optional[str]:
        if name in self._list_rules:
            return self._list_rules[name]
        from hassil import RangeSlotList, TextSlotList

        slot_list = self.matcher.slot_lists.get(name)
        rule: Optional[str]
        if isinstance(slot_list, TextSlotList):
            texts = {self.words(getattr(v.text_in, "text", "")) for v in slot_list.values}
            body = sorted(t for t in texts if t)
            rule = self._add(f"list{len(self._list_rules)}", " | ".join(body)) if body else None
        elif isinstance(slot_list, RangeSlotList):
            rule = "<number>"
        else:
            # Free text: only the phrases given (an open word loop makes decoding far too slow).
            texts = {self.words(p) for p in self.phrases}
            body = sorted(t for t in texts if t)
            rule = self._add(f"free{len(self._list_rules)}", " | ".join(body)) if body else None
        self._list_rules[name] = rule
        return rule

    def _add(self, name: str, body: str) -> str:
        for existing, text in self._rules.items():  # one rule per distinct list keeps the FSG small
            if text == body:
                return f"<{existing}>"
        self._rules[name] = body
        return f"<{name}>"

    # -- the grammar -------------------------------------------------------
    def build(self) -> str:
        sentences = []
        for intent in self.matcher.intents.intents.values():
            for data in intent.data:
                for sentence in data.sentences:
                    text = self.expression(sentence.expression)
                    if text:
                        sentences.append(text)
        self._rules.setdefault("number", _NUMBER_RULE)
        clause = " | ".join(f"( {s} )" for s in sorted(set(sentences)))
        lines = ["#JSGF V1.0;", "grammar omniact;",
                 "public <request> = [ <filler> ] <clause> ( [ <connector> ] [ <filler> ] <clause> )* ;",
                 "<connector> = " + " | ".join(CONNECTORS) + " ;",
                 "<filler> = " + " | ".join(FILLERS) + " ;",
                 f"<clause> = {clause} ;"]
        lines += [f"<{name}> = {body} ;" for name, body in self._rules.items()]
        return "\n".join(lines) + "\n"


def vocabulary_words(texts: Iterable[str]) -> set[str]:
    return {t for text in texts for t in _TOKEN.findall(text.lower())}
