"""A contact sheet of hairstyles on one body, as in docs/hair_styles.png.

Each tile is the preview renderer's front and back view of the head and shoulders (the body cut
below the chest so the framing fits the hair), with the style's groom at preview density. It builds
a body and grows hair on it, so it is a script beside the stages, not part of the hair stage.

Run:

    python examples/hair_styles.py -o docs/hair_styles.png [--strands 20000] [--device cuda]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

DEFAULT_LOOKS = (
    ("straight", "long", "none"), ("wavy", "long", "none"), ("curly", "shoulder", "none"), ("afro", "short", "none"),
    ("bob", "chin", "none"), ("pixie", "short", "none"), ("short", "short", "beard"), ("buzz", "buzz", "stubble"),
    ("bald", "bald", "full-beard"), ("ponytail", "long", "none"), ("bun", "long", "none"), ("braids", "long", "none"),
    ("dreadlocks", "shoulder", "none"), ("mohawk", "short", "goatee"),
)
COLORS = ((0.23, 0.16, 0.10), (0.65, 0.3, 0.15), (0.86, 0.73, 0.46), (0.06, 0.05, 0.04))


def head_and_shoulders(body, below: float = 0.3):
    """The body's triangles within ``below`` metres under the crown, as one preview mesh."""
    from tailor_warp.preview import SKIN, PreviewMesh

    top = float(body.vertices[:, 1].max())
    faces = body.faces[(body.vertices[body.faces][:, :, 1] > top - below).all(axis=1)]
    used, compact = np.unique(faces, return_inverse=True)
    return PreviewMesh(body.vertices[used], compact.reshape(-1, 3), SKIN)


def style_sheet(out: Path, looks=DEFAULT_LOOKS, strands: int = 20_000, size: int = 240, device: str | None = None) -> Path:
    """Render every (style, length, facial hair) of ``looks`` front and back into one PNG at ``out``."""
    from tailor_warp.body import build_body
    from tailor_warp.hair import grow_hair
    from tailor_warp.hair.preview import preview_strands
    from tailor_warp.images import write_png
    from tailor_warp.preview import contact_sheet, render_view
    from tailor_warp.spec import HairSpec

    body = build_body()
    mesh = head_and_shoulders(body)
    tiles = []
    for index, (style, length, facial) in enumerate(looks):
        spec = HairSpec(style=style, length=length, facial_hair=facial, color_rgb=COLORS[index % len(COLORS)])
        hair = grow_hair(spec, body, strands=strands, seed=index, device=device)
        drawn = preview_strands(hair)
        views = [render_view([mesh], view, size, size, device, strands=drawn) for view in ("front", "back")]
        tiles.append(np.concatenate(views, axis=0))
    columns = 7
    rows = [contact_sheet(tiles[i : i + columns]) for i in range(0, len(tiles), columns)]
    width = max(r.shape[1] for r in rows)
    rows = [np.pad(r, ((0, 0), (0, width - r.shape[1]), (0, 0)), constant_values=237) for r in rows]
    return write_png(Path(out), np.concatenate(rows, axis=0))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--out", default="docs/hair_styles.png", help="PNG to write (default docs/hair_styles.png)")
    parser.add_argument("--strands", type=int, default=20_000, help="scalp strands per style (default 20000)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")
    args = parser.parse_args(argv)
    print(style_sheet(Path(args.out), strands=args.strands, device=args.device))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
