"""Which code leaves Warp's current CUDA stream on a handle Warp does not know (capture's "unknown stream").

Wraps Device.set_stream to log (thread, handle, caller) and wp.capture_begin to dump the log on failure,
then runs bench generate --avatars N in this process with the pickled body.
Usage: python stream_diag.py BODY.pkl N
"""
import json
import pickle
import sys
import threading
import traceback
from pathlib import Path

import warp as wp
from warp._src import context as ctx

import tailor_warp.body

body = pickle.loads(Path(sys.argv[1]).read_bytes())
tailor_warp.body.build_body = lambda *a, **k: body
log = []
orig_set = ctx.Device.set_stream

def set_stream(self, stream, sync=True):
    handle = int(stream.cuda_stream or 0)
    frames = [f"{Path(f.filename).name}:{f.lineno}:{f.name}" for f in traceback.extract_stack(limit=9)[:-1]]
    log.append((threading.current_thread().name, handle, type(stream).__name__, getattr(stream, "owner", None), frames[-6:]))
    return orig_set(self, stream, sync)

ctx.Device.set_stream = set_stream
orig_begin = ctx.capture_begin
begins = {"n": 0}

def capture_begin(*a, **k):
    begins["n"] += 1
    dev = wp.get_device("cuda:0")
    own = int(dev._stream.cuda_stream or 0)
    try:
        return orig_begin(*a, **k)
    except Exception as e:
        print(f"CAPTURE FAILED #{begins['n']}: {e}; current handle {own:#x} thread {threading.current_thread().name}", flush=True)
        handles = {}
        for t, h, *_ in log:
            handles[h] = handles.get(h, 0) + 1
        print("set_stream handles:", {f"{h:#x}": n for h, n in handles.items()}, flush=True)
        threads = sorted({t for t, *_ in log})
        print("threads that set streams:", threads, flush=True)
        for entry in log[-14:]:
            print("  ", entry, flush=True)
        raise

ctx.capture_begin = capture_begin
wp.capture_begin = capture_begin

import argparse
import importlib

bench = importlib.import_module("tailor_warp.bench.generate")
parser = argparse.ArgumentParser()
bench.add_arguments(parser)
try:
    rows = bench.measure(parser.parse_args(["--device", "cuda", "--avatars", sys.argv[2]]))
    for row in rows if isinstance(rows, list) else [rows]:
        print(json.dumps(row)[:3000], flush=True)
finally:
    threads = sorted({t for t, *_ in log})
    print("END threads that set streams:", threads, "set_stream calls", len(log), flush=True)
    odd = [e for e in log if e[0] != "MainThread"]
    for entry in odd[:10]:
        print("  non-main:", entry, flush=True)
