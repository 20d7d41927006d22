"""``omniact calibrate``: calibrate a camera with a checkerboard or ChArUco board
and write its OpenCV calibration YAML (the file ``[settings.cameras.views.NAME]
file`` names).

    omniact calibrate --images 'shots/*.png' --cols 9 --rows 6 --square 0.025 --out front.yaml
    omniact calibrate --config desk.toml --camera front --views 15 --out front.yaml
    omniact calibrate ... --board-to-base 0.4 -0.1 0.0 0 0 1.5708   # adds camera_to_base

Live capture (``--config`` and ``--camera``) reads the deployment's camera
through its driver and keeps a view whenever the board is seen, at least
``--interval`` seconds after the last: move the board between views. With
``--board-to-base`` (the board's pose in the robot base frame: x y z rx ry rz,
or 16 numbers) the first view (or ``--pose-image``) also gives the camera's
pose, so lay the board there for that view.
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from typing import Any

HELP = "calibrate a camera with a checkerboard or ChArUco board; writes OpenCV calibration YAML"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__.split("\n\n", 1)[1] if __doc__ else None
    src = parser.add_argument_group("where the views come from (one of)")
    src.add_argument("--images", help="image files (a glob, quoted)")
    src.add_argument("--config", help="deployment file (or name) whose camera to capture from")
    src.add_argument("--camera", help="the camera device in --config")
    board = parser.add_argument_group("the board")
    board.add_argument("--board", choices=["checkerboard", "charuco"], default="checkerboard")
    board.add_argument("--cols", type=int, default=9, help="inner corners (checkerboard) or squares (ChArUco) across")
    board.add_argument("--rows", type=int, default=6, help="the same, down")
    board.add_argument("--square", type=float, default=0.025, help="square side in metres")
    board.add_argument("--marker", type=float, help="ChArUco marker side in metres")
    board.add_argument("--dictionary", default="DICT_4X4_50", help="ChArUco dictionary")
    live = parser.add_argument_group("live capture")
    live.add_argument("--views", type=int, default=15, help="views to collect")
    live.add_argument("--interval", type=float, default=1.0, help="seconds between kept views")
    live.add_argument("--timeout", type=float, default=120.0, help="give up after this many seconds")
    ext = parser.add_argument_group("camera-to-base")
    ext.add_argument("--board-to-base", type=float, nargs="+", metavar="V",
                     help="the board's pose in the base frame: x y z rx ry rz (m, rad) or 16 numbers")
    ext.add_argument("--pose-image", help="the image with the board at that pose (default: the first view)")
    parser.add_argument("--out", required=True, help="the calibration YAML to write")


def run(args: argparse.Namespace) -> int:
    from omniact_sdk.errors import ConfigError

    from ..boards import Board, calibrate, camera_to_base, detect, pose_matrix

    try:
        board = Board(kind=args.board, cols=args.cols, rows=args.rows, square=args.square, marker=args.marker,
                      dictionary=args.dictionary)
    except ValueError as exc:
        raise ConfigError(f"board: {exc}") from None
    if bool(args.images) == bool(args.config or args.camera):
        raise ConfigError("give either --images, or --config and --camera")
    if args.images:
        images = _load_images(args.images)
    else:
        if not (args.config and args.camera):
            raise ConfigError("live capture needs both --config and --camera")
        images = _capture(args, board)
    sizes = {im.shape[:2] for im in images}
    if len(sizes) != 1:
        raise ConfigError(f"the views have different sizes {sorted(sizes)}: calibrate one resolution at a time")
    height, width = next(iter(sizes))
    views = [(i, v) for i, v in ((i, detect(board, im)) for i, im in enumerate(images)) if v is not None]
    print(f"board ({board.describe()}) found in {len(views)} of {len(images)} images")
    try:
        result = calibrate(board, [v for _, v in views], width, height)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    model = result.model
    print(f"fx {model.fx:.1f} fy {model.fy:.1f} cx {model.cx:.1f} cy {model.cy:.1f} px; "
          f"distortion {', '.join(f'{d:.4f}' for d in model.distortion)}; reprojection error {result.rms:.3f} px")
    if args.board_to_base:
        try:
            pose = pose_matrix(args.board_to_base)
        except ValueError as exc:
            raise ConfigError(f"--board-to-base: {exc}") from None
        view = detect(board, _load_images(args.pose_image)[0]) if args.pose_image else views[0][1]
        if view is None:
            raise ConfigError(f"the board is not found in {args.pose_image}")
        model = camera_to_base(model, view, pose)
        t = model.camera_to_base[:3] if model.camera_to_base else ()
        print("camera position in the base frame: " + ", ".join(f"{row[3]:.3f}" for row in t) + " m")
    out = model.save(args.out, avg_reprojection_error=round(result.rms, 4), views=result.views,
                     board=board.describe(), calibration_time=time.strftime("%Y-%m-%d %H:%M:%S"))
    print(f"wrote {out}")
    return 0


def _load_images(pattern: str) -> list[Any]:
    import cv2

    from omniact_sdk.errors import ConfigError

    paths = sorted(glob.glob(pattern)) or ([pattern] if pattern and not any(c in pattern for c in "*?[") else [])
    images = []
    for p in paths:
        bgr = cv2.imread(p, cv2.IMREAD_COLOR)
        if bgr is None:
            raise ConfigError(f"cannot read image {p}")
        images.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    if not images:
        raise ConfigError(f"no images match {pattern!r}")
    return images


def _capture(args: argparse.Namespace, board: Any) -> list[Any]:
    """Views from the deployment's camera, through its driver."""
    from omniact_sdk.config import load_deployment
    from omniact_sdk.errors import ConfigError
    from omniact_sdk.hal import Camera
    from omniact_sdk.runtime import build_devices, plugin_host

    from ..boards import detect

    dep = load_deployment(args.config)
    if args.camera not in dep.devices:
        raise ConfigError(f"--camera: no device {args.camera!r} in {args.config}; devices: {', '.join(dep.devices)}")
    only = dep.model_copy(update={"devices": {args.camera: dep.devices[args.camera]}})
    camera = build_devices(only, plugin_host(only))[args.camera]
    if not isinstance(camera, Camera):
        raise ConfigError(f"--camera: {args.camera!r} is a {type(camera).__name__}, not a camera")
    kept: list[Any] = []
    deadline = time.monotonic() + args.timeout
    last = -float("inf")
    with camera:
        while len(kept) < args.views and time.monotonic() < deadline:
            frame = camera.read()
            if frame.timestamp - last < args.interval or detect(board, frame.image) is None:
                continue
            kept.append(frame.image)
            last = frame.timestamp
            print(f"  view {len(kept)}/{args.views}", file=sys.stderr, flush=True)
    if len(kept) < args.views:
        print(f"only {len(kept)} views with the board within {args.timeout:g} s", file=sys.stderr)
    return kept
