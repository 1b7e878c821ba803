"""One template built, fitted and settled on one body as generate does, rendered front, side and back.

    python settled_preview.py TEMPLATE OUT_DIR [BODY]   (writes OUT_DIR/preview_*.png and settled.pkl)
"""
import pickle
import sys
from pathlib import Path

from tailor_warp.body import build_body
from tailor_warp.fit import FitSettings, fit_garment
from tailor_warp.garments import build_garment, find_template
from tailor_warp.preview import avatar_meshes, render_previews
from tailor_warp.sim.settle import settle
from tailor_warp.spec import BodySpec, GarmentSpec

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

bodies, fits = settle_matrix._fit_bodies()
template, out = sys.argv[1], Path(sys.argv[2])
body = build_body(BodySpec(**bodies[sys.argv[3] if len(sys.argv) > 3 else "average"]))
fit = dict(fits.get(template, {}))
garment = build_garment(template, body, find_template(template).cut_words(fit) or None, device="cpu")
fitted, _ = fit_garment(garment, body, GarmentSpec(category=garment.category, template=template, fit=fit), settings=FitSettings(device="cpu"),
                        progress=False)
[settled], _ = settle(body, [fitted], device="cpu", progress=False)
out.mkdir(parents=True, exist_ok=True)
(out / "settled.pkl").write_bytes(pickle.dumps(settled))
for name, g in (("built", garment), ("fitted", fitted), ("settled", settled)):
    render_previews(avatar_meshes(body, [g]), out / name, width=384, height=576)
