"""The settled garments' panels laid flat, each triangle coloured by its strain against the pattern.

Usage: python strain_picture.py OUT.png TEMPLATE_settled.pkl ... (the pickles strain_where.py writes).
White is unstrained, yellow 2 % (issue 18's p95 limit), red 5 % or more; one row per garment.
"""
import pickle
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from tailor_warp.flatten import pattern_strain

PX_PER_M = 500
GAP = 30


def colour(strain: float) -> tuple[int, int, int]:
    t = float(np.clip(strain / 0.02, 0.0, 1.0))
    if strain <= 0.02:  # white to yellow
        return (255, 255, int(255 * (1 - t)))
    t = float(np.clip((strain - 0.02) / 0.03, 0.0, 1.0))  # yellow to red
    return (255, int(255 * (1 - t)), 0)


rows = []
for path in sys.argv[2:]:
    g = pickle.loads(Path(path).read_bytes())
    strain = pattern_strain(g.vertices, g.faces, g.uv_faces, g.pattern_uv)
    uv = np.asarray(g.pattern_uv, dtype=np.float64)
    panels = []
    for p, name in enumerate(g.panels):
        faces = np.asarray(g.uv_faces)[g.panel_of_face == p]
        if len(faces):
            pts = uv[np.unique(faces)]
            panels.append((name, faces, strain[g.panel_of_face == p], pts.min(axis=0), pts.max(axis=0)))
    width = sum(int((hi[0] - lo[0]) * PX_PER_M) + GAP for _, _, _, lo, hi in panels) + GAP
    height = max(int((hi[1] - lo[1]) * PX_PER_M) for _, _, _, lo, hi in panels) + 4 * GAP
    image = Image.new("RGB", (width, height), (235, 235, 235))
    draw = ImageDraw.Draw(image)
    x = GAP
    for name, faces, s, lo, hi in panels:
        for tri, value in zip(faces, s):
            corners = [(x + (uv[k, 0] - lo[0]) * PX_PER_M, 3 * GAP + (hi[1] - uv[k, 1]) * PX_PER_M) for k in tri]
            draw.polygon(corners, fill=colour(float(value)))
        draw.text((x, 30), name, fill=(0, 0, 0))  # panels as narrow as a gore: a line each for name and figure
        draw.text((x, 44), f"p95 {np.percentile(s, 95) * 100:.1f} %", fill=(0, 0, 0))
        x += int((hi[0] - lo[0]) * PX_PER_M) + GAP
    draw.text((GAP, 8), f"{g.template}, {len(panels)} panels", fill=(0, 0, 0))
    rows.append(image)
sheet = Image.new("RGB", (max(r.width for r in rows), sum(r.height for r in rows)), (235, 235, 235))
y = 0
for r in rows:
    sheet.paste(r, (0, y))
    y += r.height
ImageDraw.Draw(sheet).text((GAP, sheet.height - 16), "white 0 %, yellow 2 %, red >= 5 % (largest principal stretch - 1)", fill=(0, 0, 0))
sheet.save(sys.argv[1])
