"""Which earlier rules a later sentence ends: the stale-rule question asked
one pair at a time, through the real memory.

Each item (``benchmarks/data/memory/supersede_{dev,heldout}.json``, format
``omniact-supersede/1``) is a few things a person said weeks apart, a later
sentence, and the indices of the earlier ones that no longer hold after it.
Every item runs in a fresh :class:`~omniact_sdk.memory.HierarchicalMemory`:
each sentence is its own episode, a day apart; the ``full`` context for a
neutral request is read before and after the later sentence. An earlier
sentence is *shown* when its opening words are in that context.

- a retired sentence still shown after is a **stale** rule (what the
  long-horizon benchmark's stale rate counts);
- a sentence that should hold, shown right after it was said but not at the
  end, was **wrongly retired** (also when another earlier sentence retired
  it: they all hold together);
- a sentence memory never showed, even right after it was said, is not
  scored (the durable reader's question, scored by ``--extraction``).

    omniact bench memory --supersede dev|heldout|all
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Optional

DATA = Path(__file__).resolve().parents[4] / "benchmarks" / "data" / "memory"
FORMAT = "omniact-supersede/1"
REQUEST = "What should I keep in mind today?"
DAY = 86400.0


def load(split: str) -> list[dict[str, Any]]:
    path = DATA / f"supersede_{split}.json"
    if not path.exists():
        raise SystemExit(f"bench memory: no supersession items {path}")
    data = json.loads(path.read_text("utf-8"))
    if data.get("format") != FORMAT:
        raise SystemExit(f"bench memory: {path} is {data.get('format')!r}, not {FORMAT!r}")
    items = data["items"]
    for it in items:
        bad = [i for i in it["retires"] if not 0 <= i < len(it["said"])]
        if bad:
            raise SystemExit(f"bench memory: {it['id']} retires {bad}, but says only {len(it['said'])} sentences")
    return items


def _opening(sentence: str, words: int = 8) -> str:
    return " ".join(sentence.lower().split()[:words]).rstrip(",.;:!?")


def _shown(context: str, sentence: str) -> bool:
    return _opening(sentence) in " ".join(context.lower().split())


def run_item(item: dict[str, Any], *, meaning: bool = True) -> dict[str, Any]:
    """One item through a fresh memory: which earlier sentences were shown
    before and after the later one."""
    from omniact_sdk.memory import HierarchicalMemory, InMemoryStore
    from omniact_sdk.memory.events import parse_event

    mem = HierarchicalMemory(InMemoryStore(), budget_tokens=4000, meaning=meaning)
    try:
        t = 1_767_000_000.0
        kept: list[bool] = []  # each earlier sentence shown right after it was said
        for k, text in enumerate([*item["said"], item["then"]]):
            if k == len(item["said"]):
                before = mem.context(REQUEST, strategy="full").text
            mem.record(parse_event({"kind": "user_request", "text": text, "timestamp": t + k * DAY}))
            mem.close_segment("subtask done")
            mem.settle()
            if k < len(item["said"]):
                kept.append(_shown(mem.context(REQUEST, strategy="full").text, text))
        after = mem.context(REQUEST, strategy="full").text
    finally:
        mem.close()
    said = item["said"]
    return {"id": item["id"], "kept": kept, "before": [_shown(before, s) for s in said],
            "after": [_shown(after, s) for s in said], "retires": list(item["retires"])}


def score(results: list[dict[str, Any]], items: list[dict[str, Any]]) -> dict[str, Any]:
    by_id = {it["id"]: it for it in items}
    stale = retired_ok = wrong = kept = unscored = early = 0
    exact = 0
    errors: list[dict[str, Any]] = []
    for r in results:
        ok = True
        for i, (b, a) in enumerate(zip(r["before"], r["after"])):
            should_go = i in r["retires"]
            if not r.get("kept", r["before"])[i]:
                unscored += 1
                continue
            if not b:  # the earlier sentences all hold together: one retired by another is lost
                early += 1
                wrong += 1
                ok = False
                continue
            if should_go and a:
                stale += 1
                ok = False
            elif should_go:
                retired_ok += 1
            elif not a:
                wrong += 1
                ok = False
            else:
                kept += 1
        exact += ok
        if not ok:
            it = by_id[r["id"]]
            errors.append({"id": r["id"], "then": it["then"], "retires": r["retires"],
                           "shown_after": [i for i, a in enumerate(r["after"]) if a],
                           "shown_before": [i for i, b in enumerate(r["before"]) if b]})

    def ratio(a: int, b: int) -> Optional[float]:
        return round(a / b, 4) if b else None

    return {"items": len(results), "items_right": exact, "item_accuracy": ratio(exact, len(results)),
            "to_retire": stale + retired_ok, "stale": stale, "stale_rate": ratio(stale, stale + retired_ok),
            "to_keep": kept + wrong, "wrongly_retired": wrong, "wrong_retire_rate": ratio(wrong, kept + wrong),
            "retired_before_the_later_sentence": early, "unscored_sentences": unscored, "errors": errors}


def evaluate(split: str, *, meaning: bool = True, progress: bool = True) -> dict[str, Any]:
    items = load(split)
    t0 = time.perf_counter()
    results = []
    for n, it in enumerate(items, 1):
        results.append(run_item(it, meaning=meaning))
        if progress and (n % 20 == 0 or n == len(items)):
            print(f"  [{split}] {n}/{len(items)}", flush=True)
    out = score(results, items)
    out.update(split=split, memory="meaning" if meaning else "words only",
               s_per_item=round((time.perf_counter() - t0) / max(1, len(items)), 3))
    return out


def main(splits: list[str], out: Path, *, words_only: bool = False) -> int:
    report = {s: evaluate(s, meaning=not words_only) for s in splits}
    out.mkdir(parents=True, exist_ok=True)
    path = out / ("memory_supersede_words.json" if words_only else "memory_supersede.json")
    path.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    head = f"{'split':<9}{'memory':<12}{'items':>6}{'right':>7}{'stale':>13}{'wrongly retired':>18}"
    print(head)
    print("-" * len(head))
    for s, r in report.items():
        print(f"{s:<9}{r['memory']:<12}{r['items']:>6}{r['item_accuracy'] or 0:>7.2f}"
              f"{r['stale']:>5}/{r['to_retire']:<3} {r['stale_rate'] or 0:.2f}"
              f"{r['wrongly_retired']:>9}/{r['to_keep']:<3} {r['wrong_retire_rate'] or 0:.2f}")
    print(f"wrote {path}")
    return 0
