"""``tailor bench body``: Anny model build time (cold and warm), seconds per body, peak memory.

Cold: a fresh process with an empty temporary ``ANNY_CACHE_DIR`` builds the model from Anny's
assets (what a fresh machine pays once). Warm: a fresh process that loads Anny's cache, which is
what every later process pays. Per body: ``build_body`` on a spread of specs once the model is
loaded in this process (phenotypes to mesh, skeleton, landmarks, measurements; requested
heights add the height inversion). Peak memory is this process's maximum resident set size.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

_BUILD_IN_CHILD = (
    "import json, resource, time\n"
    "t = time.perf_counter()\n"
    "from tailor_warp.body.model import anny_model\n"
    "anny_model()\n"
    "print(json.dumps({'seconds': time.perf_counter() - t,"
    " 'peak_rss_mb': resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))\n"
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--bodies", type=int, default=8, help="bodies to time once the model is loaded (default 8)")
    parser.add_argument("--skip-cold", action="store_true", help="skip the cold build (minutes on a small CPU)")


def _build_in_subprocess(cache_dir: str | None) -> dict:
    env = dict(os.environ)
    if cache_dir is not None:
        env["ANNY_CACHE_DIR"] = cache_dir
    result = subprocess.run([sys.executable, "-c", _BUILD_IN_CHILD], env=env, capture_output=True, text=True, check=True)
    return json.loads(result.stdout.strip().splitlines()[-1])


def _specs(count: int):
    from tailor_warp.spec import BodySpec

    specs = []
    for i in range(count):
        t = i / max(count - 1, 1)
        phenotypes = {"gender": t, "weight": 0.2 + 0.6 * (1 - t), "muscle": 0.3 + 0.4 * t}
        height_cm = 150.0 + 35.0 * ((i * 7) % count) / max(count - 1, 1) if i % 2 else None
        specs.append(BodySpec(phenotypes=phenotypes, age_years=20.0 + 50.0 * t, height_cm=height_cm))
    return specs


def measure(args: argparse.Namespace) -> dict:
    from tailor_warp.body import build_body

    row: dict[str, float | int | str] = {}
    if not args.skip_cold:
        with tempfile.TemporaryDirectory(prefix="anny-cold-") as cache:
            cold = _build_in_subprocess(cache)
        row.update(model_build_cold_s=cold["seconds"], model_build_cold_peak_rss_mb=cold["peak_rss_mb"])
    warm = _build_in_subprocess(None)
    row.update(model_build_warm_s=warm["seconds"], model_build_warm_peak_rss_mb=warm["peak_rss_mb"])

    start = time.perf_counter()
    build_body()
    row["first_body_in_process_s"] = time.perf_counter() - start
    specs = _specs(args.bodies)
    times = []
    for spec in specs:
        start = time.perf_counter()
        build_body(spec)
        times.append(time.perf_counter() - start)
    with_height = [t for t, s in zip(times, specs) if s.height_cm is not None]
    row.update(
        bodies=len(times),
        body_s_mean=sum(times) / len(times),
        body_s_max=max(times),
        body_with_height_cm_s_mean=sum(with_height) / len(with_height) if with_height else float("nan"),
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    )
    return row
