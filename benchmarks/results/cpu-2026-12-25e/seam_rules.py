"""The flatten's own strain on a settled garment under four seam rules (tailor_warp.flatten.seam_lengths swapped):
a sewn edge's two sides redrawn at the edge's 3D length (the rule at e736b2b), at the mean of the lengths the two
panels' own ARAP flattenings give them, at that mean floored at the 3D length (kept), and the kept rule with the
outline's closing gap spread over every edge instead of the open ones.

    python seam_rules.py SETTLED.pkl    (a settled Garment pickled by ../cpu-2026-12-25d/hem_creep.py or dart_trial.py)

Runs against tailor_warp at b819dfa, where the flatten had the rule as its own function; e35c6a5's successor went
back to e736b2b's rule (the 3D length), so the "kept" below means kept at b819dfa.

Prints p95 and peak of the largest principal stretch - 1 of the 3D shape against each new pattern, the p95
compression, the largest seam mismatch and the p95 per panel.
"""
import pickle
import sys
from pathlib import Path

import numpy as np

from tailor_warp import flatten
from tailor_warp.sewing import garment_seams, seam_length_mismatch

kept_rule, kept_outline = flatten.seam_lengths, flatten._redrawn_outline


def in_3d(seams, free_length, points):
    return {(min(i, j), max(i, j)): float(np.linalg.norm(points[i] - points[j])) for side in (seams.a, seams.b) for i, j in side.tolist()}


def plain_mean(seams, free_length, points):
    return {(min(i, j), max(i, j)): 0.5 * (free_length[(min(i, j), max(i, j))] + free_length[(min(k, m), max(k, m))])
            for side, other in ((seams.a, seams.b), (seams.b, seams.a)) for (i, j), (k, m) in zip(side.tolist(), other.tolist())}


def gap_over_every_edge(loop_uv, target, sewn):
    return kept_outline(loop_uv, target, np.ones_like(sewn))


g = pickle.loads(Path(sys.argv[1]).read_bytes())
panel = np.asarray(g.panel_of_face)
for name, rule, outline in (("3D length", in_3d, kept_outline), ("mean of the free lengths", plain_mean, kept_outline),
                            ("mean, never below the 3D length (kept)", kept_rule, kept_outline),
                            ("kept, the gap over every edge", kept_rule, gap_over_every_edge)):
    flatten.seam_lengths, flatten._redrawn_outline = rule, outline
    pattern, _ = flatten.flattened_pattern(g)
    stretches = flatten.pattern_stretches(g.vertices, g.faces, g.uv_faces, pattern)
    strain = stretches[:, 0] - 1.0
    per_panel = " ".join(f"{n}:{np.percentile(strain[panel == k], 95):.4f}" for k, n in enumerate(g.panels))
    print(f"{name}: p95 {np.percentile(strain, 95):.4f} max {strain.max():.4f} compress p95 {np.percentile(1 - stretches[:, 1], 95):.4f} "
          f"mismatch {seam_length_mismatch(pattern, garment_seams(g)).max() * 1e3:.2f} mm | {per_panel}")
