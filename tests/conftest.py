"""Shared test settings. Heavy objects (the Anny model, Warp modules) are built once per session."""

from __future__ import annotations

import warp as wp

wp.config.quiet = True  # kernels still compile once and are cached on disk; keep test output readable
