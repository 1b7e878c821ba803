"""Nothing lost: atomic writes keep earlier results when a write fails."""

from __future__ import annotations

import json
import os

import pytest

from tailor_warp.atomic import atomic_path, ensure_writable_dir, write_json_atomic, write_text_atomic
from tailor_warp.errors import OutputPathError


def test_write_replaces_content(tmp_path):
    target = tmp_path / "a" / "report.json"
    write_json_atomic(target, {"x": 1})
    write_json_atomic(target, {"x": 2})
    assert json.loads(target.read_text()) == {"x": 2}
    assert os.listdir(target.parent) == ["report.json"]


def test_failed_write_keeps_earlier_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "layer.usda"
    write_text_atomic(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("writer crashed")
    assert target.read_text() == "old"
    assert os.listdir(tmp_path) == ["layer.usda"]


def test_temporary_keeps_suffix_for_format_sniffing_writers(tmp_path):
    with atomic_path(tmp_path / "albedo.png") as tmp:
        assert tmp.suffix == ".png"
        tmp.write_bytes(b"x")


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write anywhere; permission bits do not apply")
def test_unwritable_folder_is_output_path_error(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    with pytest.raises(OutputPathError, match="not writable"):
        ensure_writable_dir(locked)


def test_folder_under_a_file_is_output_path_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(OutputPathError, match="cannot be created"):
        write_text_atomic(blocker / "out" / "x.txt", "y")
    assert blocker.read_text() == ""


def test_outputs_get_the_usual_file_mode_not_mkstemps_private_one(tmp_path):
    target = write_text_atomic(tmp_path / "avatar.usda", "#usda 1.0\n")
    mask = os.umask(0)
    os.umask(mask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~mask
