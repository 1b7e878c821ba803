"""Shared test settings. Heavy objects (the Anny model, Warp modules) are built once per session."""

from __future__ import annotations

import warp as wp

wp.config.log_level = wp.LOG_WARNING  # modules still compile once and are cached; keep output readable
