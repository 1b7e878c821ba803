"""``tailor bench body``: Anny model build time (cold and warm), seconds per body, peak memory.

Cold: a fresh process with an empty temporary ``ANNY_CACHE_DIR`` builds the model from Anny's
assets (what a fresh machine pays once). Warm: a fresh process that loads Anny's cache, which is
what every later process pays; importing torch and Anny is timed apart from it. Per body:
``build_body`` on a spread of specs once the model is loaded in this process (phenotypes to
mesh, skeleton, landmarks, measurements; requested heights add the height inversion), as wall
time and as this process's CPU time, which is what a busy shared machine does not inflate
(the 1-minute load average is printed beside them). Peak memory is the maximum resident set.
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
    "t0 = time.perf_counter()\n"
    "import anny, torch\n"
    "t1 = time.perf_counter()\n"
    "from tailor_warp.body.model import anny_model\n"
    "anny_model()\n"
    "t2 = time.perf_counter()\n"
    "print(json.dumps({'import_s': t1 - t0, 'model_s': t2 - t1,"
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

    row: dict[str, float | int | str] = {"load_average_1min": os.getloadavg()[0], "cpu_count": os.cpu_count() or 0}
    if not args.skip_cold:
        with tempfile.TemporaryDirectory(prefix="anny-cold-") as cache:
            cold = _build_in_subprocess(cache)
        row.update(model_build_cold_s=cold["model_s"], model_build_cold_peak_rss_mb=cold["peak_rss_mb"])
    warm = _build_in_subprocess(None)
    row.update(import_torch_anny_s=warm["import_s"], model_build_warm_s=warm["model_s"],
               model_build_warm_peak_rss_mb=warm["peak_rss_mb"])

    start = time.perf_counter()
    build_body()
    row["first_body_in_process_s"] = time.perf_counter() - start
    specs = _specs(args.bodies)
    wall, cpu = [], []
    for spec in specs:
        start, start_cpu = time.perf_counter(), time.process_time()
        build_body(spec)
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    with_height = [t for t, s in zip(wall, specs) if s.height_cm is not None]
    row.update(
        bodies=len(wall),
        body_s_mean=sum(wall) / len(wall),
        body_s_max=max(wall),
        body_cpu_s_mean=sum(cpu) / len(cpu),
        body_with_height_cm_s_mean=sum(with_height) / len(with_height) if with_height else float("nan"),
        peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    )
    return row
