"""The settle with one Newton model kept across its passes (tailor_warp.sim.scene.SceneCache) against a model
built for every pass: the seconds, the host seconds spent building models, and how far apart the results are.

Usage: python settle_scene.py [DEVICE]: the manifest's t-shirt and trousers built (not fitted) on the average
body, settled as generate settles them, both ways in this process. Output: settle_scene_DEVICE.txt.
"""
import importlib
import sys
import time

import numpy as np

from tailor_warp.body import build_body
from tailor_warp.garments import build_garment
from tailor_warp.spec import BodySpec

# the modules themselves: tailor_warp.sim exports functions of these names
scene_module = importlib.import_module("tailor_warp.sim.scene")
settle_module = importlib.import_module("tailor_warp.sim.settle")

device = sys.argv[1] if len(sys.argv) > 1 else "cpu"
body = build_body(BodySpec())
garments = [build_garment(t, body, device=device) for t in ("tshirt", "trousers")]
built = []
real_build = scene_module.build_model


def timed_build(*args, **kwargs):
    started = time.perf_counter()
    out = real_build(*args, **kwargs)
    built.append(time.perf_counter() - started)
    return out


scene_module.build_model = timed_build


class EveryPass:
    """A cache that never gives a model back: the settle as it was, a build per pass."""

    def model_for(self, *args):
        return timed_build(*args)


results = {}
for name, cache in (("a model per pass", EveryPass), ("one model kept", scene_module.SceneCache)):
    settle_module.SceneCache = cache
    built.clear()
    started = time.perf_counter()
    settled, report = settle_module.settle(body, garments, device=device, progress=False)
    wall = time.perf_counter() - started
    results[name] = settled
    print(f"{name}: settle {wall:.1f} s, {len(built)} model builds {sum(built):.2f} s, frames per pass {report.frames}")
a, b = results.values()
for g, h in zip(a, b):
    print(f"{g.name}: largest vertex difference {np.abs(g.vertices - h.vertices).max() * 1000:.4f} mm, "
          f"pattern {np.abs(g.pattern_uv - h.pattern_uv).max() * 1000:.4f} mm")
