#!/usr/bin/env python3
"""Train the durable-statement reader of memory (omniact_sdk/memory/durable.py).

Training data: the shipped exemplars plus the dev split of
benchmarks/data/memory/extraction_dev.json. The held-out split is never read
here. ``--cv`` reports 5-fold cross-validation on dev (exemplars always in
training) for choosing the regularisation and the threshold; without it the
weights are trained on everything and written to
omniact_sdk/memory/data/durable_reader.json.

    .venv/bin/python scripts/train_durable_reader.py [--cv] [--l2 1e-4] [--threshold 0.6]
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


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cv", action="store_true", help="5-fold cross-validation on dev; writes nothing")
    ap.add_argument("--l2", type=float, default=1e-4)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--threshold", type=float, default=0.6,
                    help="summed probability of the kept labels a sentence needs to be kept")
    args = ap.parse_args(argv)

    from omniact_sdk.memory.durable import load_exemplars, train
    from omniact_sdk.nlu.encoder import MiniLMEncoder

    enc = MiniLMEncoder()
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


if __name__ == "__main__":
    sys.exit(main())
