"""Where a warm avatar's host time goes: Python's profiler over one avatar generated after a first one.

The GPU is busy a small share of a warm avatar (``tailor bench generate --profile``); this names the
host functions that take the rest. cProfile slows Python calls, so read the shares, not the seconds.
Usage: python host_profile.py OUT_DIR [tailor bench generate arguments, e.g. --device cuda]
Writes OUT_DIR/host_profile.pstats and prints the 45 functions with the most time of their own and
the 45 with the most time below them.
"""

import argparse
import cProfile
import pstats
import sys
import time
from pathlib import Path

from tailor_warp.bench import generate as bench

parser = argparse.ArgumentParser(prog="host_profile.py OUT_DIR")
bench.add_arguments(parser)
args = parser.parse_args(sys.argv[2:])
started = time.perf_counter()
bench._one_avatar(args, args.seed)
print(f"first avatar {time.perf_counter() - started:.1f} s", flush=True)
profiler = cProfile.Profile()
profiler.enable()
warm = bench._one_avatar(args, args.seed + 1)
profiler.disable()
print(f"profiled warm avatar {warm['seconds']:.1f} s: {warm['summary']['seconds']}", flush=True)
out = Path(sys.argv[1]) / "host_profile.pstats"
profiler.dump_stats(out)
for order in ("tottime", "cumulative"):
    pstats.Stats(str(out)).strip_dirs().sort_stats(order).print_stats(45)
