"""How well memory tells durable statements from the rest: precision and
recall of the durable-statement reader on labelled utterances
(``benchmarks/data/memory/extraction_{dev,heldout}.json``; dev is for
tuning, heldout never), by meaning and by the old cue words.

    omniact bench memory --extraction [--split dev|heldout|all]
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any, Iterable, Optional

DATA = Path(__file__).resolve().parents[4] / "benchmarks" / "data" / "memory"


def score(preds: Iterable[tuple[str, str, str]]) -> dict[str, Any]:
    """Scores of (text, gold, predicted) triples: durable-vs-not and revocation
    precision/recall, label accuracy, and the misses."""
    from omniact_sdk.memory.durable import DURABLE

    preds = list(preds)
    tp = sum(g in DURABLE and p in DURABLE for _, g, p in preds)
    fp = sum(g not in DURABLE and p in DURABLE for _, g, p in preds)
    fn = sum(g in DURABLE and p not in DURABLE for _, g, p in preds)
    rtp = sum(g == "revocation" and p == "revocation" for _, g, p in preds)
    rfp = sum(g != "revocation" and p == "revocation" for _, g, p in preds)
    rfn = sum(g == "revocation" and p != "revocation" for _, g, p in preds)
    # Anything kept (durable or revocation) against anything that should be.
    kept = {"revocation", *DURABLE}
    ktp = sum(g in kept and p in kept for _, g, p in preds)
    kfp = sum(g not in kept and p in kept for _, g, p in preds)
    kfn = sum(g in kept and p not in kept for _, g, p in preds)

    def ratio(a: int, b: int) -> Optional[float]:
        return round(a / b, 4) if b else None

    return {
        "items": len(preds),
        "durable_precision": ratio(tp, tp + fp), "durable_recall": ratio(tp, tp + fn),
        "revocation_precision": ratio(rtp, rtp + rfp), "revocation_recall": ratio(rtp, rtp + rfn),
        "kept_precision": ratio(ktp, ktp + kfp), "kept_recall": ratio(ktp, ktp + kfn),
        "label_accuracy": ratio(sum(g == p for _, g, p in preds), len(preds)),
        "errors": [{"text": t, "gold": g, "read": p} for t, g, p in preds if g != p],
    }


def cross_validate(dev: list[tuple[str, str]], *, folds: int = 5, l2: Optional[float] = None,
                   steps: Optional[int] = None, threshold: Optional[float] = None) -> dict[str, Any]:
    """``folds``-fold cross-validation on dev (the shipped exemplars always train):
    how the reader does on dev sentences it was not trained on. Defaults: the
    shipped weights' own settings."""
    from omniact_sdk.memory.durable import DurableReader, load_exemplars, load_weights, train
    from omniact_sdk.nlu.encoder import MiniLMEncoder

    shipped = load_weights()
    l2 = l2 if l2 is not None else shipped["trained_on"]["l2"]
    steps = steps if steps is not None else shipped["trained_on"]["steps"]
    threshold = threshold if threshold is not None else shipped["threshold"]
    enc = MiniLMEncoder()
    exemplars = load_exemplars()
    preds: list[tuple[str, str, str]] = []
    for f in range(folds):
        test = [x for i, x in enumerate(dev) if i % folds == f]
        fit = exemplars + [x for i, x in enumerate(dev) if i % folds != f]
        reader = DurableReader(enc, weights=train(enc, fit, l2=l2, steps=steps), threshold=threshold)
        preds += [(t, gold, reader.read(t).label) for t, gold in test]
    return score(preds)


def evaluate(split: str) -> dict[str, Any]:
    from omniact_sdk.memory.durable import DurableReader, _read_by_cues

    path = DATA / f"extraction_{split}.json"
    if not path.exists():
        raise SystemExit(f"bench memory: no labelled utterances {path}")
    items = json.loads(path.read_text("utf-8"))["items"]
    reader = DurableReader()
    t0 = time.perf_counter()
    meaning = [(it["text"], it["label"], reader.read(it["text"]).label) for it in items]
    ms = (time.perf_counter() - t0) * 1000 / max(1, len(items))
    cues = [(it["text"], it["label"], _read_by_cues(it["text"]).label) for it in items]
    out = {"split": split, "reader": "meaning" if reader.uses_model else "cue words",
           "ms_per_sentence": round(ms, 2), "meaning": score(meaning), "cue_words": score(cues)}
    updates = DATA / f"update_{split}.json"
    if updates.exists() and reader.uses_model:
        out["update_reader"] = evaluate_updates(json.loads(updates.read_text("utf-8"))["items"], reader.encoder)
    if split == "dev" and reader.uses_model:
        # The shipped reader is trained on dev: its dev score is a training score.
        out["note"] = "the reader is trained on this split; meaning_cross_validated is the honest dev number"
        out["meaning_cross_validated"] = cross_validate([(it["text"], it["label"]) for it in items])
    return out


def evaluate_updates(items: list[dict[str, str]], encoder: Any) -> dict[str, Any]:
    """Precision and recall of ``update`` for the update reader (memory/updates.py), and for the
    change words alone (what memory used before it), on labelled sentences."""
    from omniact_sdk.memory.meaning import has_change_word
    from omniact_sdk.memory.updates import UpdateReader

    reader = UpdateReader()
    texts = [it["text"] for it in items]
    gold = [it["label"] == "update" for it in items]
    probs = reader.probability(encoder.encode(texts), texts)

    def pr(said: list[bool]) -> dict[str, Any]:
        tp = sum(s and g for s, g in zip(said, gold))
        return {"precision": round(tp / max(1, sum(said)), 3), "recall": round(tp / max(1, sum(gold)), 3)}

    return {"items": len(items), "updates": sum(gold), "reader": pr([p >= reader.threshold for p in probs]),
            "change_words": pr([has_change_word(t) for t in texts])}


def main(splits: list[str], out: Path) -> int:
    report = {s: evaluate(s) for s in splits}
    out.mkdir(parents=True, exist_ok=True)
    path = out / "memory_extraction.json"
    path.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    head = f"{'split':<9}{'reader':<25}{'durable P':>10}{'R':>7}{'revoke P':>10}{'R':>7}{'labels':>8}"
    print(head)
    print("-" * len(head))
    for s, r in report.items():
        for name in ("meaning", "meaning_cross_validated", "cue_words"):
            if name not in r:
                continue
            m = r[name]
            print(f"{s:<9}{name:<25}{m['durable_precision'] or 0:>10.2f}{m['durable_recall'] or 0:>7.2f}"
                  f"{m['revocation_precision'] or 0:>10.2f}{m['revocation_recall'] or 0:>7.2f}{m['label_accuracy']:>8.2f}")
    for s, r in report.items():
        if "update_reader" in r:
            u = r["update_reader"]
            print(f"{s:<9}update reader: P {u['reader']['precision']:.2f} R {u['reader']['recall']:.2f}; "
                  f"change words: P {u['change_words']['precision']:.2f} R {u['change_words']['recall']:.2f} "
                  f"({u['updates']} updates of {u['items']})")
    print(f"wrote {path}")
    return 0
