"""The hem of a pickled settled skirt: its mean, least and largest radius about the waist's centre, the
crest-to-trough spread of its radius in 5-degree bins, and how many waves go round.

    python hem_wave.py SETTLED.pkl
"""
import pickle
import sys
from pathlib import Path

import numpy as np

garment = pickle.loads(Path(sys.argv[1]).read_bytes())
v = np.asarray(garment.vertices)
y = v[:, 1]
centre = v[y > y.max() - 0.02].mean(axis=0)
hem = v[y < y.min() + 0.01]
radius = np.hypot(hem[:, 0] - centre[0], hem[:, 2] - centre[2])
turn = np.arctan2(hem[:, 0] - centre[0], hem[:, 2] - centre[2])
binned = np.array([b.mean() for b in np.array_split(radius[np.argsort(turn)], 72)])
print(f"hem y {hem[:, 1].mean():.3f}, radius mean {radius.mean():.3f} min {radius.min():.3f} max {radius.max():.3f}, "
      f"crest-trough in 5-degree bins: {binned.max() - binned.min():.3f}")
print("waves (sign changes / 2):", int((np.diff(np.sign(binned - binned.mean())) != 0).sum() / 2))
