"""The content-keyed stage cache: hits, misses, forced recomputes, crashes and concurrent writers."""

from __future__ import annotations

import hashlib
import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import spawn_helpers

from tailor_warp.cache import KEY_FILE, cached_stage, canonical_json, source_digest, stage_key
from tailor_warp.errors import InvalidParameterError

VERSIONS = {"tailor-warp": "1.0"}


def _writer(calls: list[str], text: str = "body"):
    def compute(folder: Path) -> None:
        calls.append(text)
        (folder / "out.txt").write_text(text)

    return compute


def test_canonical_json_is_the_sorted_compact_form():
    assert canonical_json({"b": [1, 2.5], "a": {"y": True, "x": None}}) == '{"a":{"x":null,"y":true},"b":[1,2.5]}'
    expected = hashlib.sha256(b'{"a":1,"b":"s"}').hexdigest()
    assert stage_key({"b": "s", "a": 1}) == expected == stage_key({"a": 1, "b": "s"})


def test_keys_follow_content_of_arrays_dataclasses_and_paths():
    @dataclass
    class Part:
        name: str
        length: float

    base = {"part": Part("tee", 0.6), "mesh": np.arange(6.0).reshape(2, 3), "file": Path("/a/b"), "n": np.int64(3)}
    same = {"part": Part("tee", 0.6), "mesh": np.arange(6.0).reshape(2, 3), "file": Path("/a/b"), "n": 3}
    assert stage_key(base) == stage_key(same)
    for changed in (
        {**base, "part": Part("tee", 0.61)},
        {**base, "mesh": np.arange(6.0).reshape(3, 2)},  # same bytes, other shape
        {**base, "mesh": np.arange(6, dtype=np.float32).reshape(2, 3)},
        {**base, "file": Path("/a/c")},
    ):
        assert stage_key(changed) != stage_key(base)


def test_unhashable_inputs_are_rejected():
    with pytest.raises(InvalidParameterError, match="NaN"):
        stage_key({"x": float("nan")})
    with pytest.raises(InvalidParameterError, match="object"):
        stage_key({"x": object()})


def test_same_inputs_hit_changed_inputs_miss(tmp_path):
    calls: list[str] = []
    first, hit = cached_stage(tmp_path, "body", {"height": 1.7}, _writer(calls), versions=VERSIONS)
    assert not hit and (first / "out.txt").read_text() == "body"
    again, hit = cached_stage(tmp_path, "body", {"height": 1.7}, _writer(calls), versions=VERSIONS)
    assert hit and again == first and calls == ["body"]
    other, hit = cached_stage(tmp_path, "body", {"height": 1.8}, _writer(calls), versions=VERSIONS)
    assert not hit and other != first and calls == ["body", "body"]
    newer, hit = cached_stage(tmp_path, "body", {"height": 1.7}, _writer(calls), versions={"tailor-warp": "1.1"})
    assert not hit and newer not in (first, other)
    recorded = json.loads((first / KEY_FILE).read_text())
    assert recorded == {"stage": "body", "inputs": {"height": 1.7}, "versions": VERSIONS}


def test_force_recomputes_and_replaces_the_entry(tmp_path):
    calls: list[str] = []
    entry, _ = cached_stage(tmp_path, "fit", {"g": 1}, _writer(calls, "old"), versions=VERSIONS)
    forced, hit = cached_stage(tmp_path, "fit", {"g": 1}, _writer(calls, "new"), force=True, versions=VERSIONS)
    assert not hit and forced == entry and (entry / "out.txt").read_text() == "new" and calls == ["old", "new"]
    assert sorted(p.name for p in (tmp_path / "fit").iterdir()) == [entry.name]  # nothing left aside


def test_a_compute_that_raises_leaves_nothing(tmp_path):
    def broken(folder: Path) -> None:
        (folder / "half.txt").write_text("half")
        raise RuntimeError("solver diverged")

    with pytest.raises(RuntimeError, match="diverged"):
        cached_stage(tmp_path, "sim", {"g": 1}, broken, versions=VERSIONS)
    assert list((tmp_path / "sim").iterdir()) == []
    calls: list[str] = []
    _, hit = cached_stage(tmp_path, "sim", {"g": 1}, _writer(calls), versions=VERSIONS)
    assert not hit and calls == ["body"]


def test_a_killed_compute_leaves_no_entry_and_its_scratch_is_cleaned(tmp_path):
    markers = tmp_path / "markers"
    markers.mkdir()
    code = (
        "import spawn_helpers, sys; "
        f"spawn_helpers.compute_slowly({str(tmp_path / 'cache')!r}, {str(markers)!r}, None, 30.0)"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")])}
    child = subprocess.Popen([sys.executable, "-c", code], env=env)
    try:
        _wait_for(lambda: list(markers.iterdir()), timeout=60)
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
    stage_dir = tmp_path / "cache" / "body"
    assert [p.name for p in stage_dir.iterdir() if not p.name.startswith(".tmp-")] == []
    assert any(p.name.startswith(".tmp-") for p in stage_dir.iterdir())  # the dead compute's scratch
    path, hit = spawn_helpers.compute_slowly(str(tmp_path / "cache"), str(markers), None, 0.0)
    assert not hit and sorted(p.name for p in stage_dir.iterdir()) == [Path(path).name]


def test_concurrent_writers_of_one_key_leave_one_whole_entry(tmp_path):
    markers = tmp_path / "markers"
    markers.mkdir()
    context = multiprocessing.get_context("spawn")
    barrier = context.Manager().Barrier(2)
    with context.Pool(2) as pool:
        results = pool.starmap(spawn_helpers.compute_slowly, [(str(tmp_path / "cache"), str(markers), barrier, 0.5)] * 2)
    assert len(list(markers.iterdir())) == 2  # both really computed, at the same time
    (first, _), (second, _) = results
    assert first == second
    entry = Path(first)
    writer = (entry / "a.txt").read_text()
    assert (entry / "b.txt").read_text() == writer  # both files from the same writer
    assert sorted(p.name for p in entry.parent.iterdir()) == [entry.name]
    path, hit = spawn_helpers.compute_slowly(str(tmp_path / "cache"), str(markers), None, 0.0)
    assert hit and path == first


def test_source_digest_changes_with_the_code(tmp_path, monkeypatch):
    module = tmp_path / "stage_code_for_test.py"
    module.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = source_digest("stage_code_for_test")
    assert source_digest("stage_code_for_test") == before
    module.write_text("X = 2\n")
    assert source_digest("stage_code_for_test") != before
    assert len(source_digest("tailor_warp.usd")) == 64  # a package: every file below it
    with pytest.raises(InvalidParameterError, match="not importable"):
        source_digest("no_such_module_here")


def test_bad_stage_names_are_rejected(tmp_path):
    with pytest.raises(InvalidParameterError, match="stage name"):
        cached_stage(tmp_path, "../escape", {}, _writer([]))


def _wait_for(condition, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("condition not met in time")
        time.sleep(0.05)
