"""The direction of the largest principal stretch of the hottest 10 % of faces, in the pattern frame.
Usage: python strain_direction.py TEMPLATE_settled.pkl"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp.flatten import vertex_of_uv

g = pickle.loads(Path(sys.argv[1]).read_bytes())
uv = np.asarray(g.pattern_uv, float); into = vertex_of_uv(g.faces, g.uv_faces, len(uv))
P = np.asarray(g.vertices, float)[into]
f = np.asarray(g.uv_faces)
D2 = np.stack([uv[f[:, 1]] - uv[f[:, 0]], uv[f[:, 2]] - uv[f[:, 0]]], axis=2)  # (F,2,2)
D3 = np.stack([P[f[:, 1]] - P[f[:, 0]], P[f[:, 2]] - P[f[:, 0]]], axis=2)  # (F,3,2)
F = D3 @ np.linalg.inv(D2)
C = np.transpose(F, (0, 2, 1)) @ F
w, v = np.linalg.eigh(C)
stretch = np.sqrt(w[:, 1]) - 1
dirn = v[:, :, 1]
hot = stretch > np.percentile(stretch, 90)
print("hot faces: |u| share of the stretch direction (1 = around the body, 0 = along the grain):",
      np.round(np.percentile(np.abs(dirn[hot, 0]), [10, 50, 90]), 2))
print(f"stretch along u (around) p95 {np.percentile(np.sqrt(C[:, 0, 0]) - 1, 95) * 100:.2f} %, along v (grain) p95 {np.percentile(np.sqrt(C[:, 1, 1]) - 1, 95) * 100:.2f} %")
