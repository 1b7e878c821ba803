"""An experiment for issue 18's re-drape drift: a waistband that grips. The demo's garments settled and
simcheck'ed as `generate` does, except that after every flatten of the settle the trousers' pattern is
drawn narrower across its waistband: within BAND of the waist edge, across the grain, by up to the grip
(g at the waist, falling linearly to 0 at BAND below it), as an elastic casing draws a waist in. The
product's flatten keeps the waist at its 3D length.

Run from the checkout root after `tailor generate -o out/demo` (the newest t-shirt and trousers fits in
the stage cache are the demo's):  .venv/bin/python benchmarks/results/cpu-2026-12-24/waist_grip.py 0,0.03,0.06
"""

import dataclasses
import glob
import importlib
import os
import pickle
import sys
import time

import numpy as np
from scipy.spatial import cKDTree

from tailor_warp.body import build_body
from tailor_warp.flatten import vertex_of_uv
from tailor_warp.parse import parse_prompt
from tailor_warp.pipeline import DEFAULT_CACHE_DIR, DEFAULT_PROMPT, GenerateSettings, _layered
from tailor_warp.sim import simcheck
from tailor_warp.sim.settle import panel_of_uv, settle
from tailor_warp.texture.stage import texture_fabrics
from tailor_warp.uv_layout import pack_pieces

settle_module = importlib.import_module("tailor_warp.sim.settle")  # the package exports settle(), which hides the module

BAND = 0.03  # m of pattern below the waist edge that the grip draws in

spec = parse_prompt(DEFAULT_PROMPT).spec
body = build_body(spec.body)
fits = {}
for entry in sorted(glob.glob(str(DEFAULT_CACHE_DIR / "fit" / "*" / "result.pickle")), key=os.path.getmtime):
    with open(entry, "rb") as f:
        garment, _ = pickle.load(f)
    fits[garment.name] = garment
fitted, _ = _layered(spec.garments, [fits[g.template] for g in spec.garments], GenerateSettings())
fabrics = texture_fabrics(spec.garments, 0)
reflattened = settle_module._reflattened


def gripped(garment, grip: float):
    """The garment with its pattern drawn in across the waistband (see the module docstring)."""
    waist = np.isin(vertex_of_uv(garment.faces, garment.uv_faces, len(garment.pattern_uv)), np.concatenate(garment.boundaries["waist"]))
    panel = panel_of_uv(garment)
    pattern = np.array(garment.pattern_uv, dtype=np.float64)
    for p in range(len(garment.panels)):
        mine, edge = panel == p, (panel == p) & waist
        weight = np.clip(1.0 - cKDTree(pattern[edge]).query(pattern[mine])[0] / BAND, 0.0, 1.0)
        middle = pattern[edge, 0].mean()
        pattern[mine, 0] = middle + (pattern[mine, 0] - middle) * (1.0 - grip * weight)
    return dataclasses.replace(garment, pattern_uv=pattern, uv=pack_pieces(pattern, panel))


for grip in (float(g) for g in sys.argv[1].split(",")):
    def with_grip(garment, template, grip=grip):
        out, report = reflattened(garment, template)
        return (gripped(out, grip) if "waist" in out.boundaries and grip > 0 else out), report

    settle_module._reflattened = with_grip
    started = time.perf_counter()
    settled, report = settle(body, fitted, progress=False)
    settled = [dataclasses.replace(g, fabric=f) for g, f in zip(settled, fabrics)]
    result = simcheck(body, settled, progress=False)
    rows = []
    for g in settled:
        garment_report = result.report.garment(g.name)
        checks = {c.name: c for c in garment_report.checks}
        failing = [c.name for c in garment_report.checks if not c.passed]
        down = float((g.vertices - g.fitted_vertices)[:, 1].mean() * 1000.0)
        rows.append(f"{g.name} {garment_report.verdict}: peak {checks['peak_strain'].value * 100:.2f} %, "
                    f"p95 {checks['strain_p95'].value * 100:.2f} %, drift {checks['drift_mean'].value * 1000:.2f} mm, "
                    f"settled {down:+.1f} mm from the fit" + (f"; failing {', '.join(failing)}" if failing else ""))
    print(f"grip {grip:g} (settled at frames {report.settled_frame}, {time.perf_counter() - started:.0f} s): " + "; ".join(rows), flush=True)
