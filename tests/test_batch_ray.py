"""``tailor batch --executor ray`` on a real local Ray cluster started by the test (``ray start
--head`` on the loopback address, 2 CPUs): a SIGKILLed driver resumes with every prompt done once,
a killed worker's job is retried by Ray or recorded failed, never lost, and the same prompts give
the same avatars through the local pool and through Ray."""

from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from test_batch_scratch import attempts, kill_after_first_done, records

from tailor_warp.batch import read_manifest

pytest.importorskip("ray")

TESTS = Path(__file__).parent
BIN = Path(sys.executable).parent
JOB = "test_batch_scratch:scratch_job"
# the driver checks that the job's module imports, and the head's workers import it; Ray's releases
# we install authenticate every connection with a token, one shared by the head and the drivers
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]), "RAY_USAGE_STATS_ENABLED": "0",
       "RAY_AUTH_TOKEN": secrets.token_hex(32)}


@pytest.fixture(scope="module")
def cluster(tmp_path_factory) -> str:
    """A head node with 2 CPUs in its own session, killed whole at the end; yields its address.

    Its workers import the test's job functions, so the tests folder is on their path.
    """
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = tmp_path_factory.mktemp("ray") / "head.log"
    command = [str(BIN / "ray"), "start", "--head", "--node-ip-address", "127.0.0.1", "--port", str(port), "--num-cpus", "2",
               "--include-dashboard", "false", "--disable-usage-stats", "--block"]
    with open(log, "w") as out:
        head = subprocess.Popen(command, env=ENV, start_new_session=True, stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 120
        while "--block" not in log.read_text():  # printed once the node is up
            assert head.poll() is None, log.read_text()
            assert time.monotonic() < deadline, "the Ray head did not start in time"
            time.sleep(0.2)
        yield f"127.0.0.1:{port}"
    finally:
        os.killpg(head.pid, signal.SIGKILL)
        head.wait()


def _batch(prompts: Path, out: Path, address: str, *extra: str) -> list[str]:
    return [str(BIN / "tailor"), "batch", str(prompts), "-o", str(out), "--workers", "2", "--job", JOB,
            "--executor", "ray", "--address", address, *extra]


def test_a_killed_driver_resumes_with_every_prompt_done_once(tmp_path, cluster):
    """6 prompts, 2 in flight; the driver is SIGKILLed after the first avatar while the next one
    stalls. Ray ends the dead driver's tasks, so releasing the stall afterwards lets only the
    resumed batch's jobs finish: each prompt finishes exactly once and no scratch is left."""
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("first\n" + "".join(f"job {i} stall=60\n" for i in range(1, 6)))
    out = tmp_path / "out"
    kill_after_first_done(_batch(prompts, out, cluster), out, ENV)
    assert {r["name"] for r in records(out) if r["status"] == "done"} == {"000-first"}
    time.sleep(3)  # time for Ray to end the dead driver's tasks
    (tmp_path / "counts" / "release").touch()
    left = sorted(p.name for p in out.glob(".*.tmp-*"))  # the stalled jobs' scratch folders
    assert left

    resumed = subprocess.run([*_batch(prompts, out, cluster), "--json"], check=False, env=ENV, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    summary = json.loads(resumed.stdout)
    assert summary["ran"] == 5 and summary["removed_scratch"] == len(left)
    latest = read_manifest(out)
    assert len(latest) == 6 and all(r["status"] == "done" for r in latest.values())
    assert attempts(tmp_path, "finished") == {name: [latest[name]["summary"]["pid"]] for name in latest}
    assert list(out.glob(".*")) == []


@pytest.mark.parametrize(("retries", "status"), [(1, "done"), (0, "failed")])
def test_a_killed_worker_is_retried_or_failed_never_lost(tmp_path, cluster, retries, status):
    prompts = tmp_path / "prompts.jsonl"
    jobs = [("a", "a"), ("victim", "victim stall=60"), ("c", "c"), ("d", "d")]
    prompts.write_text("".join(json.dumps({"name": n, "prompt": p}) + "\n" for n, p in jobs))
    out = tmp_path / "out"
    batch = subprocess.Popen([*_batch(prompts, out, cluster), "--max-retries", str(retries), "--json"],
                             env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    started = tmp_path / "counts" / "victim.started"
    deadline = time.monotonic() + 120
    while not started.exists() or not started.read_text().strip():
        assert batch.poll() is None, batch.stderr.read()
        assert time.monotonic() < deadline, "the victim job did not start in time"
        time.sleep(0.05)
    os.kill(int(started.read_text().split()[0]), signal.SIGKILL)  # the Ray worker process running it
    (tmp_path / "counts" / "release").touch()
    stdout, _ = batch.communicate(timeout=300)

    latest = read_manifest(out)
    assert sorted(latest) == ["a", "c", "d", "victim"]
    assert [latest[n]["status"] for n in "acd"] == ["done"] * 3 and latest["victim"]["status"] == status
    assert json.loads(stdout)["failed"] == (status == "failed") and batch.returncode == (3 if status == "failed" else 0)
    victim_starts = attempts(tmp_path, "started")["victim"]
    if status == "done":
        assert len(victim_starts) == 2 and attempts(tmp_path, "finished")["victim"] == victim_starts[1:]
    else:
        assert len(victim_starts) == 1 and "victim" not in attempts(tmp_path, "finished")
        assert "WorkerCrashedError" in latest["victim"]["error"], latest["victim"]["error"]


def tiny_generate(prompt: str, out_dir: Path, seed: int) -> dict:
    """``generate`` at the smallest settings it accepts, with the cache of the batch's own folder."""
    from tailor_warp.pipeline import generate

    cache = Path(out_dir).parent / "cache"
    summary = generate(prompt, out_dir, seed=seed, fit_iterations=2, fit_samples=500, sim_frames=55, previews=False,
                       progress=False, cache_dir=str(cache))
    return {"ready": summary["ready"]}


@pytest.mark.slow
def test_local_pool_and_ray_give_the_same_avatars(tmp_path, cluster):
    """Each executor runs the batch with a cache of its own, so neither reuses the other's stages."""
    from pxr import Usd, UsdGeom

    prompts = tmp_path / "prompts.jsonl"
    prompts.write_text("".join(json.dumps({"name": n, "prompt": p, "seed": s}) + "\n" for n, p, s in [
        ("tee", "a woman in a red t-shirt", 3), ("shorts", "a tall man in black shorts", 8)]))
    job = "test_batch_ray:tiny_generate"
    for executor in ("local", "ray"):
        command = [str(BIN / "tailor"), "batch", str(prompts), "-o", str(tmp_path / executor), "--workers", "2", "--job", job,
                   "--executor", executor, "--address", cluster]
        ran = subprocess.run(command, check=False, env=ENV, capture_output=True, text=True, timeout=1200)
        assert ran.returncode == 0, ran.stderr

    for name in ("tee", "shorts"):
        points = []
        for executor in ("local", "ray"):
            stage = Usd.Stage.Open(str(tmp_path / executor / name / "avatar.usda"))
            meshes = {str(p.GetPath()): np.asarray(UsdGeom.Mesh(p).GetPointsAttr().Get()) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh)}
            points.append(meshes)
        assert sorted(points[0]) == sorted(points[1]) and any("/Garments/" in path for path in points[0])
        for path in points[0]:
            np.testing.assert_array_equal(points[0][path], points[1][path], err_msg=f"{name}: {path}")


@pytest.mark.parametrize(("options", "match"), [
    ({"cpus_per_job": 0, "gpus_per_job": 0}, "not both 0"),
    ({"gpus_per_job": -1}, "non-negative"),
    ({"max_retries": -1}, "max_retries=-1"),
])
def test_bad_ray_resources_are_refused_before_ray_starts(options, match):
    from tailor_warp.errors import InvalidParameterError
    from tailor_warp.ray_executor import ray_executor

    with pytest.raises(InvalidParameterError, match=match):
        ray_executor(**options)


def test_a_driver_without_the_clusters_token_is_told_which_token(tmp_path, cluster):
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("first\n")
    env = {k: v for k, v in ENV.items() if k != "RAY_AUTH_TOKEN"}
    env["HOME"] = str(tmp_path)  # no ~/.ray/auth_token either
    done = subprocess.run(_batch(prompts, tmp_path / "out", cluster), env=env, check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "RAY_AUTH_TOKEN" in done.stderr
