"""An avatar's ``report.json``: every stage that runs on its own updates its key and keeps the rest."""

from __future__ import annotations

import json
import logging
from pathlib import Path
from typing import Any

from tailor_warp.atomic import write_json_atomic

log = logging.getLogger(__name__)


def read_report(path: Path | str) -> dict[str, Any]:
    """The report at ``path`` as a dict; empty when it is missing or not a JSON object (with a warning)."""
    path = Path(path)
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError:
        log.warning("%s is not valid JSON: starting a new report", path)
        return {}
    return data if isinstance(data, dict) else {}


def update_report(path: Path | str, key: str, value: Any, item: str | None = None) -> Path:
    """Set ``report[key]`` (or ``report[key][item]``) to ``value`` and rewrite the report atomically."""
    data = read_report(path)
    if item is None:
        data[key] = value
    else:
        section = data.get(key)
        data[key] = {**(section if isinstance(section, dict) else {}), item: value}
    return write_json_atomic(path, data)
