"""Front, side and back of settled garments (pickles from ../cpu-2026-12-25d/hem_creep.py or dart_trial.py) on one
body of the acceptance matrix, one row per pickle.

    python settled_pictures.py OUT.png BODY SETTLED.pkl ...
"""
import pickle
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

from tailor_warp.body import build_body
from tailor_warp.images import write_png
from tailor_warp.preview import avatar_meshes, contact_sheet, render_view
from tailor_warp.spec import BodySpec

bodies, _ = settle_matrix._fit_bodies()
body = build_body(BodySpec(**bodies[sys.argv[2]]))
rows = []
for path in sys.argv[3:]:
    garment = pickle.loads(Path(path).read_bytes())
    rows.append(np.concatenate([render_view(avatar_meshes(body, [garment], [(0.25, 0.3, 0.5)]), view, 360, 540)
                                for view in ("front", "side", "back")], axis=1))
write_png(Path(sys.argv[1]), contact_sheet(rows))
