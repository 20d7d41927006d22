"""Render every camera of both simulated scenes to PNG.

    MUJOCO_GL=egl python examples/render_scenes.py --out sim_renders

Writes one PNG per camera (tabletop: front, side, wrist; home: overview,
living_room_cam, base_camera at several places), a frame from the middle of a
pick-and-place (the arm carrying the pillbox), and a contact sheet of them all.
"""

from __future__ import annotations

import argparse
import os
import sys


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="sim_renders", help="output folder (default: %(default)s)")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--seed", type=int, default=0, help="scene seed (object poses)")
    args = parser.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    try:
        import numpy as np

        from omniact_sim_mujoco.drivers import SimArm, SimBase, SimGripper
        from omniact_sim_mujoco.expert import PickAndPlaceRun
        from omniact_sim_mujoco.render import write_png
        from omniact_sim_mujoco.world import SimWorld
    except ImportError as exc:
        print(f"needs the sim plugin: pip install -e plugins/sim_mujoco ({exc})", file=sys.stderr)
        return 2

    os.makedirs(args.out, exist_ok=True)
    size = (args.width, args.height)
    shots: list[tuple[str, "np.ndarray"]] = []

    with SimWorld.tabletop(args.seed) as table:
        for cam in ("front", "side", "wrist"):
            shots.append((f"tabletop_{cam}", table.render(cam, *size)))
        arm, gripper = SimArm(world=table), SimGripper(world=table)
        for d in (arm, gripper):
            d.configure()
            d.activate()
        carry: dict[str, "np.ndarray"] = {}

        def grab(phase: str, t: float) -> None:
            if phase == "place":  # the arm above the basket, pillbox in the fingers
                carry["front"] = table.render("front", *size)
                carry["wrist"] = table.render("wrist", *size)

        table.phase_listeners.append(grab)
        result = PickAndPlaceRun(table, arm, gripper, "pillbox", "tray", "basket").run()
        print(f"pick_and_place: {result.code.value} {result.message}")
        shots += [("tabletop_carry_front", carry["front"]), ("tabletop_carry_wrist", carry["wrist"])]

    with SimWorld.home(args.seed) as home:
        shots.append(("home_overview", home.render("overview", *size)))
        shots.append(("home_living_room", home.render("living_room_cam", *size)))
        base = SimBase(world=home)
        base.configure()
        base.activate()
        for place in ("entrance", "sofa", "kitchen", "manipulation_station"):
            base.go_to(place, wait=False)
            home.run_until(lambda: base.status().status.done, timeout=120)
            home.settle(0.3)
            seen = home.visible_objects("base_camera")
            print(f"base at {base.status().location}: sees {', '.join(seen) or 'no objects'}")
            shots.append((f"home_base_camera_{place}", home.render("base_camera", *size)))
        shots.append(("home_overview_end", home.render("overview", *size)))

    for name, img in shots:
        write_png(os.path.join(args.out, f"{name}.png"), img)
    # Contact sheet: thumbnails, 4 per row.
    tw, th = 320, 240
    thumbs = [img[:: max(1, img.shape[0] // th), :: max(1, img.shape[1] // tw)][:th, :tw] for _, img in shots]
    rows = [np.concatenate(thumbs[i:i + 4] + [np.zeros_like(thumbs[0])] * (4 - len(thumbs[i:i + 4])), axis=1)
            for i in range(0, len(thumbs), 4)]
    write_png(os.path.join(args.out, "contact_sheet.png"), np.concatenate(rows, axis=0))
    print(f"wrote {len(shots) + 1} PNGs to {args.out}/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
