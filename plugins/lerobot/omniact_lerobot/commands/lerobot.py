"""``omniact lerobot record|train``: demonstrations to a LeRobotDataset, and a
small ACT policy trained from it on the CPU (the ``lerobot`` extra)."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict

HELP = "record sim demonstrations as a LeRobotDataset and train a LeRobot ACT policy on them (CPU)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION")
    rec = sub.add_parser("record", help="scripted-expert episodes in the MuJoCo tabletop -> LeRobotDataset")
    rec.add_argument("--episodes", type=int, default=50, help="oracle-successful episodes to keep")
    rec.add_argument("--out", required=True, help="dataset folder (must not exist unless --overwrite)")
    rec.add_argument("--seed0", type=int, default=1000, help="layout seed of the first episode")
    rec.add_argument("--item", default="cup")
    rec.add_argument("--source", default="table")
    rec.add_argument("--target", default="basket")
    rec.add_argument("--fps", type=int, default=10)
    rec.add_argument("--cameras", default="front,wrist", help="comma-separated scene cameras")
    rec.add_argument("--size", default="64x80", help="image HEIGHTxWIDTH")
    rec.add_argument("--overwrite", action="store_true")
    tr = sub.add_parser("train", help="train a small ACT policy (no pretrained backbone) on the CPU")
    tr.add_argument("--dataset", required=True, help="a LeRobotDataset folder (omniact lerobot record)")
    tr.add_argument("--out", required=True, help="checkpoint folder")
    tr.add_argument("--steps", type=int, default=2000)
    tr.add_argument("--batch-size", type=int, default=16)
    tr.add_argument("--lr", type=float, default=1e-4)
    tr.add_argument("--threads", type=int, default=1, help="torch CPU threads")
    tr.add_argument("--workers", type=int, default=1, help="data-loading processes")
    tr.add_argument("--max-minutes", type=float, default=None, help="stop after this wall time")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--chunk-size", type=int, default=10, help="actions predicted per inference")
    tr.add_argument("--n-action-steps", type=int, default=5, help="actions executed before the next inference")
    ft = sub.add_parser("features", help="copy a recorded dataset with the cup detector's features from its "
                        "camera frames as observation.environment_state (images dropped unless --keep-images)")
    ft.add_argument("--dataset", required=True, help="an image dataset (omniact lerobot record)")
    ft.add_argument("--out", required=True, help="the features dataset folder")
    ft.add_argument("--item", default="cup")
    ft.add_argument("--cameras", default="front,wrist", help="cameras the detector reads")
    ft.add_argument("--keep-images", action="store_true")
    ft.add_argument("--overwrite", action="store_true")


class _Bar:
    """A one-line progress bar on stderr (tqdm when it is there)."""

    def __init__(self, total: int, unit: str) -> None:
        try:
            from tqdm import tqdm
        except ImportError:
            tqdm = None
        self._bar = tqdm(total=total, unit=unit, file=sys.stderr) if tqdm else None
        self.done, self.total, self.unit = 0, total, unit

    def update(self, done: int, note: str = "") -> None:
        if self._bar is not None:
            self._bar.update(done - self.done)
            if note:
                self._bar.set_postfix_str(note)
        else:
            print(f"\r{done}/{self.total} {self.unit} {note}", end="", file=sys.stderr, flush=True)
        self.done = done

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        else:
            print(file=sys.stderr)


def _record(args: argparse.Namespace) -> int:
    from ..recorder import RecordConfig, record_dataset

    try:
        h, w = (int(v) for v in args.size.lower().split("x"))
    except ValueError:
        print(f"omniact lerobot record: --size must be HEIGHTxWIDTH, got {args.size!r}", file=sys.stderr)
        return 2
    cfg = RecordConfig(episodes=args.episodes, seed0=args.seed0, item=args.item, source=args.source,
                       target=args.target, fps=args.fps, cameras=tuple(c for c in args.cameras.split(",") if c),
                       height=h, width=w)
    bar = _Bar(cfg.episodes, "episodes")
    try:
        summary = record_dataset(args.out, cfg, overwrite=args.overwrite, progress=lambda n, _t: bar.update(n))
    except FileExistsError as exc:
        print(f"omniact lerobot record: {exc}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    print(json.dumps(asdict(summary)))
    return 0 if summary.episodes == cfg.episodes else 1


def _train(args: argparse.Namespace) -> int:
    from ..train import TrainConfig, train_policy

    cfg = TrainConfig(steps=args.steps, batch_size=args.batch_size, lr=args.lr, threads=args.threads, workers=args.workers,
                      max_minutes=args.max_minutes, seed=args.seed, chunk_size=args.chunk_size,
                      n_action_steps=args.n_action_steps)
    bar = _Bar(cfg.steps, "steps")
    try:
        summary = train_policy(args.dataset, args.out, cfg,
                               progress=lambda n, _t, loss: bar.update(n, f"loss {loss:.3f}"))
    except FileNotFoundError as exc:
        print(f"omniact lerobot train: {exc}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    print(json.dumps({k: v for k, v in asdict(summary).items() if k != "losses"}))
    return 0


def _features(args: argparse.Namespace) -> int:
    from ..features import derive_dataset

    try:
        with _Closing(_Bar(1, "episodes")) as bar:
            def progress(n: int, total: int) -> None:
                bar.total = total
                bar.update(n)
            summary = derive_dataset(args.dataset, args.out, item=args.item,
                                     cameras=tuple(c for c in args.cameras.split(",") if c),
                                     keep_images=args.keep_images, overwrite=args.overwrite, progress=progress)
    except (FileExistsError, ValueError) as exc:
        print(f"omniact lerobot features: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary))
    return 0


class _Closing:
    def __init__(self, bar: _Bar) -> None:
        self.bar = bar

    def __enter__(self) -> _Bar:
        return self.bar

    def __exit__(self, *exc: object) -> None:
        self.bar.close()


def run(args: argparse.Namespace) -> int:
    from omniact_sdk.errors import MissingExtraError

    actions = {"record": _record, "train": _train, "features": _features}
    if args.action not in actions:
        print("usage: omniact lerobot {record,features,train} ... (omniact lerobot ACTION --help)", file=sys.stderr)
        return 2
    try:
        return actions[args.action](args)
    except MissingExtraError as exc:
        print(f"omniact lerobot: {exc}", file=sys.stderr)
        return 2
