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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cv", action="store_true", help="5-fold cross-validation on dev; writes nothing")
    ap.add_argument("--l2", type=float, default=1e-4)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--threshold", type=float, default=0.6,
                    help="summed probability of the kept labels a sentence needs to be kept")
    ap.add_argument("--head", choices=("durable", "update"), default="durable",
                    help="which reader to train (default: the durable-statement reader)")
    args = ap.parse_args(argv)

    from omniact_sdk.memory.durable import load_exemplars, train
    from omniact_sdk.nlu.encoder import MiniLMEncoder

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


if __name__ == "__main__":
    sys.exit(main())
