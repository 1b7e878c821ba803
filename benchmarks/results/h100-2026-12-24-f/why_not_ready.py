"""One avatar on CUDA with the pickled body; prints what keeps it from READY."""
import json
import pickle
import sys
from pathlib import Path

import tailor_warp.body

body = pickle.loads(Path(sys.argv[1]).read_bytes())
tailor_warp.body.build_body = lambda *a, **k: body
from tailor_warp.pipeline import GenerateSettings, generate

out = Path(sys.argv[2])
try:
    generate("A young woman with long brown hair, wearing a red t-shirt and blue jeans", out / "avatar", settings=GenerateSettings(device="cuda", progress=False))
except SystemExit:
    pass
report = json.loads((out / "avatar" / "report.json").read_text())
def walk(d, path=""):
    if isinstance(d, dict):
        for k, v in d.items():
            walk(v, f"{path}.{k}")
    elif isinstance(d, list):
        for i, v in enumerate(d[:40]):
            walk(v, f"{path}[{i}]")
    else:
        low = path.lower()
        if any(w in low for w in ("fail", "ready", "passed", "verdict", "ok")) or d is False:
            print(path, "=", str(d)[:300])
walk(report)
