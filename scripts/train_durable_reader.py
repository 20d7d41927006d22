#!/usr/bin/env python3
"""Train the durable-statement reader of memory (omniact_sdk/memory/durable.py).

Training data: the shipped exemplars plus the dev split of
benchmarks/data/memory/extraction_dev.json. The held-out split is never read
here. ``--cv`` reports 5-fold cross-validation on dev (exemplars always in
training) for choosing the regularisation and the threshold; without it the
weights are trained on everything and written to
omniact_sdk/memory/data/durable_reader.json.

    .venv/bin/python scripts/train_durable_reader.py [--cv] [--l2 1e-4] [--threshold 0.6]

``--head update`` trains the update reader (omniact_sdk/memory/updates.py)
instead, on data/update_exemplars.json alone; with ``--cv`` it reports 5-fold
cross-validated precision and recall of ``update`` on those exemplars.

    .venv/bin/python scripts/train_durable_reader.py --head update [--cv] --l2 1e-3 --threshold 0.5

``--head supersede`` trains the supersede reader (omniact_sdk/memory/supersede.py)
on benchmarks/data/memory/supersede_dev.json (never the held-out split): one row
per (later sentence, rule in force) pair, as memory itself sees them after the
earlier sentences were said. ``--cv`` reports 5-fold cross-validation by item.

    .venv/bin/python scripts/train_durable_reader.py --head supersede [--cv] --l2 1e-2 --threshold 0.5
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEV = ROOT / "benchmarks" / "data" / "memory" / "extraction_dev.json"
OUT = ROOT / "omniact_sdk" / "memory" / "data" / "durable_reader.json"
UPDATE_OUT = ROOT / "omniact_sdk" / "memory" / "data" / "update_reader.json"
SUPERSEDE_DEV = ROOT / "benchmarks" / "data" / "memory" / "supersede_dev.json"
SUPERSEDE_OUT = ROOT / "omniact_sdk" / "memory" / "data" / "supersede_reader.json"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cv", action="store_true", help="5-fold cross-validation on dev; writes nothing")
    ap.add_argument("--l2", type=float, default=1e-4)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--threshold", type=float, default=0.6,
                    help="summed probability of the kept labels a sentence needs to be kept")
    ap.add_argument("--head", choices=("durable", "update", "supersede"), default="durable",
                    help="which reader to train (default: the durable-statement reader)")
    args = ap.parse_args(argv)

    from omniact_sdk.memory.durable import load_exemplars, train
    from omniact_sdk.nlu.encoder import MiniLMEncoder

    if args.head == "supersede":
        return _supersede_head(args)
    enc = MiniLMEncoder()
    if args.head == "update":
        return _update_head(enc, args)
    exemplars = load_exemplars()
    dev = [(it["text"], it["label"]) for it in json.loads(DEV.read_text("utf-8"))["items"]]
    if args.cv:
        from omniact_bench.benchmarks.memory_extraction import cross_validate

        print(json.dumps(cross_validate(dev, l2=args.l2, steps=args.steps, threshold=args.threshold), indent=1))
        return 0
    weights = train(enc, exemplars + dev, l2=args.l2, steps=args.steps)
    weights["threshold"] = args.threshold
    weights["trained_on"] = {"exemplars": len(exemplars), "dev": len(dev),
                             "dev_sha256": hashlib.sha256(DEV.read_bytes()).hexdigest()[:16],
                             "l2": args.l2, "steps": args.steps}
    OUT.write_text(json.dumps(weights) + "\n", encoding="utf-8")
    print(f"wrote {OUT} ({OUT.stat().st_size // 1024} KiB)")
    return 0


def _update_head(enc, args: argparse.Namespace) -> int:
    from omniact_sdk.memory.updates import UpdateReader, load_update_exemplars, train_update_reader

    items = load_update_exemplars()
    if args.cv:
        tp = fp = fn = 0
        for k in range(5):
            train_items = [it for i, it in enumerate(items) if i % 5 != k]
            test = [it for i, it in enumerate(items) if i % 5 == k]
            reader = UpdateReader(weights={**train_update_reader(enc, train_items, l2=args.l2, steps=args.steps),
                                           "threshold": args.threshold})
            probs = reader.probability(enc.encode([t for t, _ in test]), [t for t, _ in test])
            for (_, label), p in zip(test, probs):
                said = p >= reader.threshold
                tp += said and label == "update"
                fp += said and label != "update"
                fn += (not said) and label == "update"
        print(json.dumps({"items": len(items), "precision": round(tp / max(tp + fp, 1), 3),
                          "recall": round(tp / max(tp + fn, 1), 3), "l2": args.l2, "threshold": args.threshold}))
        return 0
    weights = train_update_reader(enc, items, l2=args.l2, steps=args.steps)
    weights["threshold"] = args.threshold
    weights["trained_on"] = {"exemplars": len(items), "l2": args.l2, "steps": args.steps}
    UPDATE_OUT.write_text(json.dumps(weights) + "\n", encoding="utf-8")
    print(f"wrote {UPDATE_OUT} ({UPDATE_OUT.stat().st_size // 1024} KiB)")
    return 0


def supersede_rows(items: list[dict]) -> list[tuple[str, list[list[float]], list[int]]]:
    """(item id, feature rows, labels) per item: the earlier sentences are said to a
    fresh memory, then the later one is scored against every rule memory holds."""
    from omniact_sdk.memory import HierarchicalMemory, InMemoryStore
    from omniact_sdk.memory.events import parse_event

    out = []
    for it in items:
        mem = HierarchicalMemory(InMemoryStore(), budget_tokens=4000)
        try:
            mem._judge_missing = True  # the rows must not depend on the weights being trained
            t = 1_767_000_000.0
            rows: list[list[float]] = []
            labels: list[int] = []
            norm = [" ".join(x.lower().split()) for x in it["said"]]
            # The earlier sentences all hold together: each one against those before it ends nothing.
            for k, text in enumerate([*it["said"], it["then"]]):
                readings = [mem._as_change(r) for r in mem.reader.read_all(text)] if mem.reader else []
                _, texts, got = mem.pair_rows(text, readings, "user")
                rows += got
                for said in texts:
                    owner = next((i for i, x in enumerate(norm) if " ".join(said.lower().split()) in x), None)
                    labels.append(int(k == len(it["said"]) and owner in it["retires"]))
                if k < len(it["said"]):
                    mem.record(parse_event({"kind": "user_request", "text": text, "timestamp": t + k * 86400.0}))
                    mem.close_segment("subtask done")
                    mem.settle()
        finally:
            mem.close()
        out.append((it["id"], rows, labels))
    return out


def _supersede_head(args: argparse.Namespace) -> int:
    from omniact_sdk.memory.supersede import PAIR_FEATURES, SupersedeReader, train_pairs

    items = json.loads(SUPERSEDE_DEV.read_text("utf-8"))["items"]
    data = supersede_rows(items)
    if args.cv:
        tp = fp = fn = 0
        for k in range(5):
            fit = [(r, y) for i, (_, rows, ys) in enumerate(data) if i % 5 != k for r, y in zip(rows, ys)]
            w = train_pairs([r for r, _ in fit], [y for _, y in fit], l2=args.l2)
            judge = SupersedeReader(weights={"features": list(PAIR_FEATURES), "w": w, "threshold": args.threshold})
            for i, (_, rows, ys) in enumerate(data):
                if i % 5 == k:
                    for r, y in zip(rows, ys):
                        said = judge.ends(r)
                        tp += said and y == 1
                        fp += said and y == 0
                        fn += (not said) and y == 1
        print(json.dumps({"pairs": sum(len(ys) for _, _, ys in data), "ends": sum(sum(ys) for _, _, ys in data),
                          "precision": round(tp / max(tp + fp, 1), 3), "recall": round(tp / max(tp + fn, 1), 3),
                          "l2": args.l2, "threshold": args.threshold}))
        return 0
    from omniact_sdk.nlu.encoder import MiniLMEncoder

    rows = [r for _, rs, _ in data for r in rs]
    ys = [y for _, _, y_ in data for y in y_]
    w = train_pairs(rows, ys, l2=args.l2)
    weights = {"format": "omniact-supersede-reader/1", "encoder": MiniLMEncoder().name,
               "features": list(PAIR_FEATURES), "w": w, "threshold": args.threshold,
               "trained_on": {"items": len(items), "pairs": len(rows), "ends": sum(ys), "l2": args.l2,
                              "dev_sha256": hashlib.sha256(SUPERSEDE_DEV.read_bytes()).hexdigest()[:16]}}
    SUPERSEDE_OUT.write_text(json.dumps(weights, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {SUPERSEDE_OUT}: " + ", ".join(f"{n} {v:+.2f}" for n, v in zip(PAIR_FEATURES, w)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
