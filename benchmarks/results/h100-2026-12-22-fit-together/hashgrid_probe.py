"""Which part of fitting two garments together went wrong at b7b5c36 (Warp's HashGrid as the mirror
grid): seconds and distance (mm, max over vertices) from each garment's own graph-replayed fit, for
the garments eager alone, together in one graph on two streams, together eager on two streams, and
together in one graph on one stream. 30 iterations, 50 000 samples.

Usage on the GPU machine: python hashgrid_probe.py BODY.pkl REPO (REPO's tests/ give the skirts).
"""

import dataclasses
import pickle
import sys
import time
from pathlib import Path

import numpy as np
import torch

body = pickle.loads(Path(sys.argv[1]).read_bytes())
sys.path.insert(0, sys.argv[2])
from tailor_warp.fit import FitSettings, fit_garment, fit_garments
from tailor_warp.fit import fit as fitting
from tailor_warp.fit.graph import graph_steps
from tests.test_fit import _two_skirts

DEVICE = "cuda:0"
items = _two_skirts(body)
graph = FitSettings(iterations=30, device=DEVICE, samples=50000)
eager = dataclasses.replace(graph, cuda_graph=False)


def timed(name, run):
    torch.cuda.synchronize()
    started = time.perf_counter()
    out = run()
    torch.cuda.synchronize()
    print(f"{name}: {time.perf_counter() - started:.2f} s", flush=True)
    return out


def one_stream():
    """Both garments' iterations in one graph, one after the other on the capturing stream."""
    fits = [fitting._GarmentFit(g, body, s, guide, graph, DEVICE) for g, s, guide in items]
    for fit in fits:
        fit.start(True)
    for outputs in graph_steps(lambda it: [fit.step(it) for fit in fits], graph.iterations, DEVICE):
        pass
    return [fit.result(0.0, out) for fit, out in zip(fits, outputs)]


alone = timed("alone graph", lambda: [fit_garment(g, body, s, guide, settings=graph) for g, s, guide in items])
runs = {
    "alone eager": timed("alone eager", lambda: [fit_garment(g, body, s, guide, settings=eager) for g, s, guide in items]),
    "together graph streams": timed("together graph streams", lambda: fit_garments(items, body, graph)),
    "together eager streams": timed("together eager streams", lambda: fit_garments(items, body, eager)),
    "together graph one stream": timed("together graph one stream", one_stream),
}
for name, result in runs.items():
    print(name, [round(float(np.abs(a[0].vertices - b[0].vertices).max()) * 1000, 4) for a, b in zip(alone, result)],
          "mm from alone graph", flush=True)
