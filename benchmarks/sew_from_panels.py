"""Issue 18's "physics decides the shape": each garment of an avatar sewn again from its flat panels
(GarmentCode's way, ``tailor_warp.sim.sew``) and compared with the settled garment the avatar delivers.

The panels start flat, 2 cm or more outside the body; their seams are pulled closed at zero gravity,
then held while gravity ramps up and the garment settles. Success looks like: the sewn garment
settles within 1.5 cm mean Chamfer distance of the delivered (settled) garment. The fitted shape's
distance is printed beside it, and ``--pictures DIR`` renders flat / sewn / delivered side by side.

Run (one JSON line per garment, appended to --out):

    python benchmarks/sew_from_panels.py out/demo/avatar.usda --garments tshirt,trousers --out benchmarks/results/sew-cpu.jsonl --pictures docs
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np


def picture(body, garment, sewn, path: Path) -> None:
    """Front and side views of the flat panels, the sewn garment and the delivered one, side by side."""
    from tailor_warp.images import write_png
    from tailor_warp.preview import avatar_meshes, contact_sheet, render_view

    flat = dataclasses.replace(garment, vertices=sewn.panels.points, faces=sewn.panels.faces)
    shapes = [flat, dataclasses.replace(garment, vertices=sewn.vertices), garment]
    images = [render_view(avatar_meshes(body, [shape], [(0.78, 0.2, 0.2)]), view, 320, 480) for shape in shapes
              for view in ("front", "side")]
    write_png(path, contact_sheet(images))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("avatar", help="an avatar.usda written by tailor generate")
    parser.add_argument("--garments", help="comma-separated garment names (default: every garment)")
    parser.add_argument("--frames", type=int, default=480, help="most frames in all, sewing included (60 fps)")
    parser.add_argument("--sewing-frames", type=int, default=90, help="zero-gravity frames that pull the seams closed")
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--out", help="a JSON-lines file the rows are appended to")
    parser.add_argument("--pictures", help="a folder for sewn_<garment>.png")
    args = parser.parse_args()

    from tailor_warp.body import read_body
    from tailor_warp.sim.drape import DrapeSettings
    from tailor_warp.sim.sew import chamfer_mean, sew
    from tailor_warp.usd.garment import read_garments

    body = read_body(args.avatar)
    garments = read_garments(args.avatar)
    wanted = args.garments.split(",") if args.garments else [g.name for g in garments]
    for garment in [g for g in garments if g.name in wanted]:
        started = time.perf_counter()
        sewn = sew(body, garment, DrapeSettings(frames=args.frames), sewing_frames=args.sewing_frames, device=args.device)
        seconds = time.perf_counter() - started
        row = {
            "avatar": args.avatar, "garment": garment.name, "template": garment.template, "device": args.device,
            "seconds": round(seconds, 1), "frames": sewn.drape.frames, "sewing_frames": args.sewing_frames,
            "settled_frame": sewn.drape.settled_frame, "stop_reason": sewn.drape.stop_reason,
            "panel_offsets_m": [round(float(o), 3) for o in sewn.panels.offsets],
            "seam_gap_after_sewing_m": round(sewn.seam_gap(args.sewing_frames), 4), "seam_gap_end_m": sewn.seam_gap(-1),
            "chamfer_to_settled_m": round(chamfer_mean(sewn.vertices, garment.vertices), 4),
            "chamfer_to_fitted_m": (round(chamfer_mean(sewn.vertices, garment.fitted_vertices), 4)
                                    if garment.fitted_vertices is not None else None),
            "vertex_distance_to_settled_m": round(float(np.linalg.norm(sewn.vertices - garment.vertices, axis=1).mean()), 4),
        }
        print(json.dumps(row), flush=True)
        if args.out:
            with open(args.out, "a") as f:
                f.write(json.dumps(row) + "\n")
        if args.pictures:
            picture(body, garment, sewn, Path(args.pictures) / f"sewn_{garment.name}.png")


if __name__ == "__main__":
    main()
