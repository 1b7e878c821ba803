"""The drape layer's kept frames, checked with the plain distance to the linear interpolation."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tailor_warp.usd.drape import DRAPE_TOLERANCE_M, kept_frames


def _worst(frames: np.ndarray, start: int, end: int) -> float:
    """Largest vertex distance of the frames inside (start, end) from their interpolation, frame by frame."""
    worst = 0.0
    for k in range(start + 1, end):
        w = (k - start) / (end - start)
        worst = max(worst, float(np.linalg.norm(frames[k] - ((1 - w) * frames[start] + w * frames[end]), axis=1).max()))
    return worst


@pytest.mark.parametrize("scale", [0.02, 0.2, 0.5])
def test_kept_frames_play_every_frame_back_and_no_span_could_be_longer(scale):
    rng = np.random.default_rng(7)
    rest = rng.random((400, 3))
    t = np.arange(60)[:, None, None] / 60.0 * scale
    frames = rest + np.array([0.0, -0.5 * 9.81, 0.0]) * t**2 + 0.002 * np.sin(40.0 * t + 3.0 * rest)  # a wobbling fall
    kept = kept_frames(frames)
    assert kept[0] == 0 and kept[-1] == len(frames) - 1
    # over 0.02 s the fall leaves its chord by g T^2 / 8 = 0.5 mm and the wobble by 0.2 mm: one span;
    # over 0.2 s by 5 cm: many
    assert (len(kept) == 2) == (scale < 0.05)
    for start, end in itertools.pairwise(kept):
        assert _worst(frames, start, end) <= DRAPE_TOLERANCE_M  # interpolation within the tolerance
        if end + 1 < len(frames):
            assert _worst(frames, start, end + 1) > DRAPE_TOLERANCE_M  # greedy: one frame more would not be
