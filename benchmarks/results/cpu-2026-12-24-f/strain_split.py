"""The settled garment's strain against its pattern split into stretch along the weft and the grain
(the pattern's u and v axes) and shear, per garment: what the largest principal stretch is made of.
Usage: python strain_split.py TEMPLATE_settled.pkl ... (the pickles strain_where.py writes)."""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.flatten import vertex_of_uv

for path in sys.argv[1:]:
    g = pickle.loads(Path(path).read_bytes())
    uv = np.asarray(g.pattern_uv, dtype=np.float64)
    points = np.asarray(g.vertices, dtype=np.float64)[vertex_of_uv(g.faces, g.uv_faces, len(uv))]
    f = np.asarray(g.uv_faces)
    flat = np.stack([uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]], axis=2)
    worn = np.stack([points[f[:, 1]] - points[f[:, 0]], points[f[:, 2]] - points[f[:, 0]]], axis=2)
    gradient = worn @ np.linalg.inv(flat)  # (F, 3, 2): the pattern's u and v axes as worn
    c = np.transpose(gradient, (0, 2, 1)) @ gradient
    principal = np.sqrt(np.linalg.eigvalsh(c)[:, 1]) - 1.0
    weft, grain = np.sqrt(c[:, 0, 0]) - 1.0, np.sqrt(c[:, 1, 1]) - 1.0
    shear = np.degrees(np.arcsin(np.clip(np.abs(c[:, 0, 1]) / np.sqrt(c[:, 0, 0] * c[:, 1, 1]), 0.0, 1.0)))
    print(f"{g.template:14s} p95: largest principal stretch {np.percentile(principal, 95) * 100:.2f} %, "
          f"weft {np.percentile(weft, 95) * 100:.2f} %, grain {np.percentile(grain, 95) * 100:.2f} %, "
          f"shear angle {np.percentile(shear, 95):.2f} deg")
