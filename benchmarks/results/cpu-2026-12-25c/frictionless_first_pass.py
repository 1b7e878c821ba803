"""settle_matrix.py with the settle's first pass draped without friction against the body (the later passes and
simcheck's re-drape with the fabric's own): does a garment that first slides to where the body holds it rest there?

    python frictionless_first_pass.py --out F --templates T --bodies B
"""
import dataclasses
import importlib
import sys
from pathlib import Path

settle_module = importlib.import_module("tailor_warp.sim.settle")  # the package exports the function under that name

drape = settle_module.drape
passes = []


def first_pass_frictionless(body_vertices, body_faces, cloths, settings, **kwargs):
    passes.append(len(passes))
    if settings.gravity_ramp_frames:  # the settle's first pass is the one that ramps gravity
        cloths = [dataclasses.replace(c, fabric=dataclasses.replace(c.fabric, friction=0.0)) for c in cloths]
    return drape(body_vertices, body_faces, cloths, settings, **kwargs)


settle_module.drape = first_pass_frictionless
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
import settle_matrix

settle_matrix.main()
