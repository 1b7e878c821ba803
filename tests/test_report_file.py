"""report.json updates: a stage sets its own key and keeps every other stage's."""

from __future__ import annotations

import json

from tailor_warp.report_file import read_report, update_report


def test_update_keeps_other_keys_and_items(tmp_path):
    path = tmp_path / "report.json"
    update_report(path, "simcheck", {"verdict": "READY"})
    update_report(path, "fit", {"seconds": 1.0}, item="tshirt")
    update_report(path, "fit", {"seconds": 2.0}, item="trousers")
    update_report(path, "fit", {"seconds": 3.0}, item="tshirt")
    assert json.loads(path.read_text()) == {
        "simcheck": {"verdict": "READY"},
        "fit": {"tshirt": {"seconds": 3.0}, "trousers": {"seconds": 2.0}},
    }


def test_invalid_or_non_object_report_starts_afresh(tmp_path, caplog):
    path = tmp_path / "report.json"
    path.write_text("{not json")
    assert read_report(path) == {}
    assert "not valid JSON" in caplog.text
    path.write_text("[1, 2]")
    assert read_report(path) == {}
    assert read_report(tmp_path / "missing.json") == {}
