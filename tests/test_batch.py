"""The batch runner with real worker processes: prompts files, a SIGKILL mid-batch and resume,
failures, crashing workers, a swapped executor and the CLI."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
import spawn_helpers

from tailor_warp.batch import MANIFEST, read_manifest, read_prompts, run_batch
from tailor_warp.cli import main
from tailor_warp.errors import InputFileError, InvalidParameterError, OutputPathError

TESTS = Path(__file__).parent
JOB = "spawn_helpers:slow_job"


@pytest.fixture
def counts(tmp_path, monkeypatch) -> Path:
    """Where jobs count their runs; workers inherit the environment."""
    folder = tmp_path / "counts"
    monkeypatch.setenv("TAILOR_TEST_COUNTS", str(folder))
    monkeypatch.setenv("TAILOR_TEST_JOB_SECONDS", "0")
    return folder


def _runs(counts: Path) -> dict[str, int]:
    return {p.stem: len(p.read_text().splitlines()) for p in counts.glob("*.log")} if counts.exists() else {}


def _manifest_lines(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / MANIFEST).read_text().splitlines()]


def test_read_prompts_txt_skips_blanks_and_comments(tmp_path):
    path = tmp_path / "prompts.txt"
    path.write_text("# my batch\n\na woman in a red midi dress\n   \n  A Man, in jeans & T-shirt!  \n")
    prompts = read_prompts(path, seed=10)
    assert [(p.prompt, p.name, p.seed) for p in prompts] == [
        ("a woman in a red midi dress", "000-a-woman-in-a-red-midi-dress", 10),
        ("A Man, in jeans & T-shirt!", "001-a-man-in-jeans-t-shirt", 11),
    ]


def test_read_prompts_jsonl_names_and_seeds(tmp_path):
    path = tmp_path / "prompts.jsonl"
    path.write_text('{"prompt": "a tall man", "name": "tall", "seed": 7}\n\n{"prompt": "a child in a hoodie"}\n')
    prompts = read_prompts(path, seed=100)
    assert [(p.prompt, p.name, p.seed) for p in prompts] == [("a tall man", "tall", 7), ("a child in a hoodie", "001-a-child-in-a-hoodie", 101)]


@pytest.mark.parametrize(
    ("suffix", "text", "error", "match"),
    [
        (".jsonl", '{"prompt": "ok"}\n{"prompt": \n', InvalidParameterError, r"prompts.jsonl:2: not valid JSON"),
        (".jsonl", '["a list"]\n', InvalidParameterError, "expected an object"),
        (".jsonl", '{"promt": "typo"}\n', InvalidParameterError, "unknown key.*promt.*expected prompt, name, seed"),
        (".jsonl", '{"prompt": ""}\n', InvalidParameterError, "'prompt' is missing or empty"),
        (".jsonl", '{"prompt": "x", "seed": -1}\n', InvalidParameterError, "'seed'"),
        (".jsonl", '{"prompt": "x", "name": "../up"}\n', InvalidParameterError, "not a usable folder name"),
        (".jsonl", '{"prompt": "x", "name": "a"}\n{"prompt": "y", "name": "a"}\n', InvalidParameterError, "already used on line 1"),
        (".txt", "# only a comment\n\n", InputFileError, "holds no prompts"),
        (".csv", "a,b\n", InputFileError, r"expected a \.txt or \.jsonl"),
    ],
)
def test_bad_prompts_files_are_rejected(tmp_path, suffix, text, error, match):
    path = tmp_path / f"prompts{suffix}"
    path.write_text(text)
    with pytest.raises(error, match=match):
        read_prompts(path)


def test_missing_prompts_file(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        read_prompts(tmp_path / "nope.txt")


def test_kill_mid_batch_then_resume_runs_every_prompt_exactly_once(tmp_path, counts, monkeypatch):
    """6 prompts, 2 workers, each ~1.5 s; the whole process group is SIGKILLed after 2 are done."""
    monkeypatch.setenv("TAILOR_TEST_JOB_SECONDS", "1.5")  # margin: the kill lands well inside jobs 3-4
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("".join(f"prompt number {i}\n" for i in range(6)))
    out = tmp_path / "out"
    command = [sys.executable, "-m", "tailor_warp.cli", "batch", str(prompts), "-o", str(out), "--workers", "2", "--job", JOB]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    batch = subprocess.Popen(command, env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while sum(r["status"] == "done" for r in _records(out)) < 2:
            assert batch.poll() is None, batch.stderr.read().decode()
            assert time.monotonic() < deadline, "the batch did not finish 2 jobs in time"
            time.sleep(0.02)
    finally:
        os.killpg(batch.pid, signal.SIGKILL)
        batch.wait()
    done_before = {r["name"] for r in _records(out) if r["status"] == "done"}
    lines_before = len(_records(out))
    assert 2 <= len(done_before) < 6  # killed in the middle
    latest = read_manifest(out)
    assert any(r["status"] == "running" for r in latest.values())  # jobs were cut off mid-run

    resumed = subprocess.run(command, env=env, check=False, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    latest = read_manifest(out)
    assert len(latest) == 6 and all(r["status"] == "done" for r in latest.values())
    assert _runs(counts) == {name: 1 for name in latest}  # none twice, none skipped
    restarted = {r["name"] for r in _records(out)[lines_before:] if r["status"] == "running"}
    assert restarted == set(latest) - done_before  # resume started exactly the unfinished ones
    for name in latest:
        assert json.loads((out / name / "result.json").read_text())["prompt"] == latest[name]["prompt"]


def test_a_failing_prompt_is_recorded_and_the_rest_finish(tmp_path, counts):
    prompts = tmp_path / "prompts.jsonl"
    prompts.write_text("".join(json.dumps({"prompt": p, "name": n}) + "\n" for n, p in [("a", "one"), ("bad", "please fail"), ("c", "three")]))
    out = tmp_path / "out"
    result = run_batch(prompts, out, workers=2, job=JOB, progress=False)
    assert sorted(result.done) == ["a", "c"] and list(result.failed) == ["bad"]
    record = read_manifest(out)["bad"]
    assert record["status"] == "failed" and record["error"] == "ValueError: prompt 'please fail' asked to fail"
    assert "Traceback" in record["traceback"] and record["seconds"] >= 0
    assert read_manifest(out)["a"]["summary"]["words"] == 1
    assert _runs(counts) == {"a": 1, "c": 1}

    # Resuming leaves the failure alone by default; --retry-failed runs it (and only it) again.
    again = run_batch(prompts, out, workers=2, job=JOB, progress=False)
    assert again.ran == [] and list(again.failed) == ["bad"]
    retried = run_batch(prompts, out, workers=2, job=JOB, retry_failed=True, progress=False)
    assert retried.ran == ["bad"] and list(retried.failed) == ["bad"] and _runs(counts) == {"a": 1, "c": 1}


def test_a_crashing_worker_fails_its_job_and_the_pool_restarts(tmp_path, counts):
    prompts = tmp_path / "prompts.jsonl"
    prompts.write_text("".join(json.dumps({"prompt": p, "name": n}) + "\n" for n, p in [("crash", "crash now"), ("b", "two"), ("c", "three")]))
    out = tmp_path / "out"
    result = run_batch(prompts, out, workers=1, job="spawn_helpers:crashing_job", progress=False)
    assert sorted(result.done) == ["b", "c"] and "died" in result.failed["crash"]
    assert _runs(counts) == {"b": 1, "c": 1}


def test_done_prompts_rerun_when_their_folder_is_gone_or_their_prompt_changed(tmp_path, counts):
    prompts = tmp_path / "prompts.jsonl"
    prompts.write_text('{"prompt": "one", "name": "a"}\n{"prompt": "two", "name": "b"}\n')
    out = tmp_path / "out"
    run_batch(prompts, out, job=JOB, progress=False)
    (out / "a" / "result.json").unlink()
    (out / "a").rmdir()
    prompts.write_text('{"prompt": "one", "name": "a"}\n{"prompt": "two, edited", "name": "b"}\n')
    result = run_batch(prompts, out, job=JOB, progress=False)
    assert sorted(result.ran) == ["a", "b"] and _runs(counts) == {"a": 2, "b": 2}
    assert run_batch(prompts, out, job=JOB, resume=False, progress=False).ran == ["a", "b"]


def test_a_swapped_executor_and_a_worker_initializer(tmp_path, counts):
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("one\ntwo\nthree\n")
    made = []

    def threads(workers, initializer):
        made.append(workers)
        return ThreadPoolExecutor(workers, initializer=initializer)

    result = run_batch(prompts, tmp_path / "out", workers=3, job=spawn_helpers.slow_job, executor=threads,
                       initializer=spawn_helpers.mark_initialized, progress=False)
    assert made == [3] and len(result.done) == 3
    summaries = [r["summary"] for r in read_manifest(tmp_path / "out").values()]
    assert all(s["pid"] == os.getpid() and os.getpid() in s["initialized"] for s in summaries)


def test_process_workers_run_the_initializer_once_each(tmp_path, counts):
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("".join(f"p{i}\n" for i in range(4)))
    run_batch(prompts, tmp_path / "out", workers=2, job=JOB, initializer=spawn_helpers.mark_initialized, progress=False)
    summaries = [r["summary"] for r in read_manifest(tmp_path / "out").values()]
    assert all(s["initialized"] == [s["pid"]] for s in summaries)  # ran once in the worker, not per job
    assert {s["pid"] for s in summaries} != {os.getpid()}


def test_a_torn_manifest_line_is_skipped_and_repaired(tmp_path, counts):
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("one\ntwo\n")
    out = tmp_path / "out"
    run_batch(prompts, out, job=JOB, progress=False)
    with open(out / MANIFEST, "a") as manifest:
        manifest.write('{"name": "000-one", "status": "runn')  # power lost mid-line
    result = run_batch(prompts, out, job=JOB, progress=False)
    assert result.ran == [] and sorted(result.done) == ["000-one", "001-two"]
    lines = (out / MANIFEST).read_text().splitlines()
    assert lines[-1].endswith('"runn')  # the repair only starts the next record on a fresh line


def test_a_second_batch_on_the_same_folder_is_refused(tmp_path, counts):
    import fcntl

    prompts = tmp_path / "prompts.txt"
    prompts.write_text("one\n")
    (tmp_path / "out").mkdir()
    with open(tmp_path / "out" / MANIFEST, "a") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        with pytest.raises(OutputPathError, match="in use by another batch"):
            run_batch(prompts, tmp_path / "out", job=JOB, progress=False)


def test_cli_exit_codes(tmp_path, counts, capsys):
    prompts = tmp_path / "prompts.txt"
    prompts.write_text("one\nplease fail\n")
    assert main(["batch", str(prompts), "-o", str(tmp_path / "out"), "--job", JOB]) == 3
    captured = capsys.readouterr()
    assert "1/2 done, 1 failed" in captured.out and "asked to fail" in captured.err
    assert main(["batch", str(tmp_path / "missing.txt"), "-o", str(tmp_path / "out"), "--job", JOB]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert main(["batch", str(prompts), "-o", str(tmp_path / "out"), "--workers", "0", "--job", JOB]) == 2
    assert main(["batch", str(prompts), "-o", str(tmp_path / "out"), "--job", "no_such_module:generate"]) == 2
    assert "not importable" in capsys.readouterr().err
    assert main(["batch", str(prompts), "-o", str(tmp_path / "out"), "--job", "missing-colon"]) == 2


def _records(out: Path) -> list[dict]:
    """The manifest's whole lines; a line being written as we read is left for the next look."""
    if not (out / MANIFEST).exists():
        return []
    records = []
    for line in (out / MANIFEST).read_text().splitlines(keepends=True):
        if line.endswith("\n"):
            records.append(json.loads(line))
    return records
