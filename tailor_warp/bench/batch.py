"""``tailor bench batch``: the same batch through the local process pool and through Ray.

One row per executor, same prompts and same number of workers: ``seconds`` for the whole
``run_batch`` (starting the pool or the local Ray cluster included), ``avatars_per_hour``, the time
spent making the executor (``executor_start_s``: Ray's ``init``; the local pool starts its
processes on first use) and what each job costs beyond its own work (``overhead_per_job_s``:
the run's time after the executor exists, times the workers, per job, less the job's own seconds
as it measured them).

By default each job is ``idle_job``, which only sleeps ``--job-seconds``, so the figures are the
executors' own costs; ``--generate`` runs the real pipeline per prompt instead (``--iters``,
``--samples``, ``--frames``, ``--device``; ``--gpus-per-job`` for Ray on a GPU machine).
"""

from __future__ import annotations

import argparse
import functools
import os
import tempfile
import time
from pathlib import Path

EXECUTORS = ("local", "ray")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--executors", default="local,ray", help="comma-separated: local, ray (default both)")
    parser.add_argument("--workers", type=int, default=2, help="jobs in flight (default 2)")
    parser.add_argument("--avatars", type=int, default=8, help="prompts in the batch (default 8)")
    parser.add_argument("--job-seconds", type=float, default=1.0, help="how long each idle job sleeps (default 1.0)")
    parser.add_argument("--generate", action="store_true", help="run generate per prompt instead of the idle job")
    parser.add_argument("--iters", type=int, help="with --generate: fit iterations (default: generate's)")
    parser.add_argument("--samples", type=int, help="with --generate: fit samples per iteration (default: generate's)")
    parser.add_argument("--frames", type=int, help="with --generate: simcheck frames (default: generate's)")
    parser.add_argument("--device", help="with --generate: cpu, cuda or cuda:N")
    parser.add_argument("--gpus-per-job", type=float, default=0.0, help="Ray: GPUs each job reserves (default 0)")
    parser.add_argument("--address", default=None, help="Ray: a cluster to use (default: a local one per run)")


def idle_job(prompt: str, out_dir: Path, seed: int, seconds: float = 1.0) -> dict:
    """A job that only waits: what the executor adds around it is then all that is measured."""
    started = time.perf_counter()
    time.sleep(seconds)
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    return {"job_seconds": time.perf_counter() - started}


def generate_job(prompt: str, out_dir: Path, seed: int, settings=None) -> dict:
    """``generate`` with the bench's settings; the job's own seconds come back in its summary."""
    from tailor_warp.pipeline import generate

    started = time.perf_counter()
    summary = generate(prompt, out_dir, seed=seed, settings=settings)
    return {"job_seconds": time.perf_counter() - started, "ready": summary["ready"]}


PROMPTS = (
    "A young woman wearing a red t-shirt and blue jeans",
    "A tall man in a navy hoodie and khaki trousers",
    "A teenage girl in a floral A-line maxi dress",
    "A slim man in a yellow tank top and black shorts",
)


def measure(args: argparse.Namespace) -> list[dict]:
    from tailor_warp.batch import process_pool, read_manifest, run_batch
    from tailor_warp.errors import InvalidParameterError

    executors = [e.strip() for e in args.executors.split(",") if e.strip()]
    if not executors or set(executors) - set(EXECUTORS):
        raise InvalidParameterError(f"--executors {args.executors!r}: expected a comma-separated list of {', '.join(EXECUTORS)}")
    rows = []
    for name in executors:
        with tempfile.TemporaryDirectory(prefix="tailor-bench-batch-") as scratch:
            prompts = Path(scratch, "prompts.txt")
            prompts.write_text("".join(f"{PROMPTS[i % len(PROMPTS)]}\n" for i in range(args.avatars)))
            if args.generate:
                from tailor_warp.pipeline import GenerateSettings

                # each executor gets a cache of its own, so neither reuses the other's stages; previews on, as
                # `tailor batch` writes them
                settings = GenerateSettings(fit_iterations=args.iters, fit_samples=args.samples, sim_frames=args.frames,
                                            device=args.device, cache_dir=os.path.join(scratch, "cache"), progress=False)
                job = functools.partial(generate_job, settings=settings)
            else:
                job = functools.partial(idle_job, seconds=args.job_seconds)
            if name == "ray":
                from tailor_warp.ray_executor import ray_executor

                make = ray_executor(args.address, gpus_per_job=args.gpus_per_job)
            else:
                make = process_pool
            start_seconds = []

            def timed(workers, initializer, make=make, start_seconds=start_seconds):
                started = time.perf_counter()
                executor = make(workers, initializer)
                start_seconds.append(time.perf_counter() - started)
                return executor

            result = run_batch(prompts, Path(scratch, "out"), workers=args.workers, job=job, executor=timed, progress=False)
            summaries = [r["summary"] for r in read_manifest(Path(scratch, "out")).values() if r["status"] == "done"]
            job_seconds = [summary["job_seconds"] for summary in summaries]
        start = sum(start_seconds)
        overhead = ((result.seconds - start) * args.workers - sum(job_seconds)) / max(len(job_seconds), 1)
        rows.append({
            "executor": name,
            "workers": args.workers,
            "avatars": args.avatars,
            "done": len(result.done),
            "ready": sum(bool(summary.get("ready")) for summary in summaries) if args.generate else None,
            "failed": len(result.failed),
            "first_failure": next(iter(result.failed.values()), None),  # the reason a row's figure is missing
            "job": "generate" if args.generate else f"idle {args.job_seconds:g} s",
            "seconds": round(result.seconds, 2),
            "avatars_per_hour": result.avatars_per_hour,
            "executor_start_s": round(start, 2),
            "overhead_per_job_s": round(overhead, 3),
            "mean_job_s": round(sum(job_seconds) / max(len(job_seconds), 1), 3),
            "load_average_1min": os.getloadavg()[0],
        })
    return rows
