"""Run one ``tailor bench`` with the average Anny body read from a pickle (GPU machine helper).

Anny's model cache (1.4 GB) cannot travel to the GPU machine and a cold build there costs
minutes of device time, so ``pack.sh`` pickles ``build_body()`` here and this script hands it to
the benchmark in place of building one. Usage: python with_body.py BODY.pkl njf|sim|fit [bench args]
"""

import argparse
import importlib
import json
import pickle
import sys
from pathlib import Path

import tailor_warp.body

body = pickle.loads(Path(sys.argv[1]).read_bytes())
tailor_warp.body.build_body = lambda *args, **kwargs: body  # the benches import it when they run
bench = importlib.import_module(f"tailor_warp.bench.{sys.argv[2]}")
parser = argparse.ArgumentParser(prog=f"bench {sys.argv[2]}")
bench.add_arguments(parser)
rows = bench.measure(parser.parse_args(sys.argv[3:]))
for row in rows if isinstance(rows, list) else [rows]:
    print(json.dumps(row), flush=True)
