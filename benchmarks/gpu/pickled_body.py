"""pytest plugin for the GPU machine: build_body() returns the average body pickled by pack.sh."""
import os
import pickle
from pathlib import Path

import tailor_warp.body

_body = pickle.loads(Path(os.environ["TAILOR_BODY_PICKLE"]).read_bytes())
tailor_warp.body.build_body = lambda *args, **kwargs: _body
