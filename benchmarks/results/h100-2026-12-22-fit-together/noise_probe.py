"""How far (mm, max over vertices) the two skirts of tests/test_fit.py end after 30 iterations:
fitted together against each alone, alone against alone again, eager against the CUDA graph.

Usage on the GPU machine: python noise_probe.py BODY.pkl REPO (REPO's tests/ give the skirts).
"""

import pickle
import sys
from pathlib import Path

import numpy as np

body = pickle.loads(Path(sys.argv[1]).read_bytes())
sys.path.insert(0, sys.argv[2])
from tailor_warp.fit import FitSettings, fit_garment, fit_garments
from tests.test_fit import _two_skirts


def apart(a, b) -> list[float]:
    return [round(float(np.abs(x[0].vertices - y[0].vertices).max()) * 1000, 4) for x, y in zip(a, b)]


items = _two_skirts(body)
graph = FitSettings(iterations=30, device="cuda:0", free_translation=False)
eager = FitSettings(iterations=30, device="cuda:0", free_translation=False, cuda_graph=False)
together = fit_garments(items, body, graph)
alone = [fit_garment(g, body, s, guide, settings=graph) for g, s, guide in items]
launched = [fit_garment(g, body, s, guide, settings=eager) for g, s, guide in items]
again = [fit_garment(g, body, s, guide, settings=graph) for g, s, guide in items]
print("together-alone", apart(together, alone), "eager-alone", apart(launched, alone), "alone-again", apart(again, alone), flush=True)
