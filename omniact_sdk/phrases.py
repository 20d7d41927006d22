"""A skill call as a short verb phrase ("go to the entrance"), rendered from the
skill's own sentence templates: what :meth:`omniact_sdk.skills.Skill.describe`
does unless a skill phrases itself. Planners use it in reports and progress
notes, so they never need to know a skill by name."""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Optional

__all__ = ["render_call", "render_template"]

_EMPTY = (None, "", "none")


class _NoValue(Exception):
    """A slot the call gives no value for: this alternative cannot be rendered."""


def _parse(text: str, i: int, close: str) -> tuple[list[Any], int]:
    """Alternatives of a group up to ``close``: a list of sequences (items are str, ("slot", name),
    ("alt", [...]) or ("opt", [...]))."""
    alts: list[list[Any]] = [[]]
    buf = ""
    while i < len(text):
        ch = text[i]
        if ch == close:
            break
        if ch in "([":
            if buf:
                alts[-1].append(buf)
                buf = ""
            inner, i = _parse(text, i + 1, ")" if ch == "(" else "]")
            alts[-1].append(("alt" if ch == "(" else "opt", inner))
        elif ch == "{":
            if buf:
                alts[-1].append(buf)
                buf = ""
            end = text.index("}", i)
            alts[-1].append(("slot", text[i + 1:end].split(":")[0].strip()))
            i = end
        elif ch == "|":
            alts[-1].append(buf)
            buf = ""
            alts.append([])
        else:
            buf += ch
        i += 1
    if buf:
        alts[-1].append(buf)
    return alts, i


def _slots(seq: Iterable[Any]) -> set[str]:
    out: set[str] = set()
    for item in seq:
        if isinstance(item, tuple) and item[0] == "slot":
            out.add(item[1])
        elif isinstance(item, tuple):
            for alt in item[1]:
                out |= _slots(alt)
    return out


def _render(seq: list[Any], params: Mapping[str, Any], used: set[str]) -> str:
    out = []
    for item in seq:
        if isinstance(item, str):
            out.append(item)
        elif item[0] == "slot":
            value = params.get(item[1])
            if value in _EMPTY:
                raise _NoValue(item[1])
            used.add(item[1])
            out.append(str(value))
        elif item[0] == "alt":
            out.append(_first(item[1], params, used))
        else:  # optional: kept when it carries a value of the call, or is just an article
            given = {s for alt in item[1] for s in _slots(alt)} & {k for k, v in params.items() if v not in _EMPTY}
            if given:
                try:
                    out.append(_first(item[1], params, used))
                except _NoValue:
                    pass
            elif any(alt == ["the"] for alt in item[1]):
                out.append("the")
            elif any(alt and all(isinstance(x, str) and not x.strip() for x in alt) for alt in item[1]):
                out.append(" ")  # "{temperature}[ ]degrees": keep the words apart
    return "".join(out)


def _first(alts: list[list[Any]], params: Mapping[str, Any], used: set[str]) -> str:
    for alt in alts:
        trial: set[str] = set()
        try:
            text = _render(alt, params, trial)
        except _NoValue:
            continue
        used |= trial
        return text
    raise _NoValue("")


def render_template(template: str, params: Mapping[str, Any]) -> Optional[tuple[str, int]]:
    """``template`` (hassil syntax, optional ``|key=value`` fixed values) filled with
    ``params``: the phrase and how many parameters it uses, or None when it does not fit."""
    from .planners.intent.matcher import split_fixed

    body, fixed = split_fixed(template)
    if any(str(params.get(k, "")).lower() != str(v).lower() for k, v in fixed.items()):
        return None
    used: set[str] = set()
    try:
        alts, _ = _parse(body, 0, "\0")
        text = _first(alts, params, used)
    except (_NoValue, ValueError):
        return None
    return " ".join(text.split()), len(used) + len(fixed)


def render_call(sentences: Iterable[str], params: Mapping[str, Any]) -> Optional[str]:
    """The template that fits the call and uses the most of its parameters, rendered."""
    best: Optional[tuple[str, int]] = None
    for template in sentences:
        got = render_template(template, params)
        if got is not None and (best is None or got[1] > best[1]):
            best = got
    return best[0] if best else None
