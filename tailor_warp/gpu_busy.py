"""How much of a span of wall time the GPU was busy, from a profiler's trace.

A step is launch-bound when the GPU idles between the host's launches; the share of wall time
the device spends in kernels, copies and memsets says which side limits it. torch's profiler
(Kineto, over CUPTI) records every device activity of the process: torch's own kernels, Warp's
and Newton's, those replayed from CUDA graphs, copies and memsets alike. Activities on several
streams overlap, so busy time is the length of the union of their intervals, not their sum.

Spans are named on the host with ``torch.profiler.record_function``: ``generate`` names its
stages ``tailor:STAGE`` when asked (``GenerateSettings.trace_stages``), and the trace's record
of each gives its interval on the same clock as the device activities.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

SPAN_PREFIX = "tailor:"


TOP_KERNELS = 3  # the device activities a span's row names, longest first


@dataclass
class Trace:
    """Device activity intervals (N, 2) with their names (N,), and named host spans
    {name: [(start, end), ...]}, in seconds on the trace's clock."""

    device: np.ndarray
    names: list[str]
    spans: dict[str, list[tuple[float, float]]]

    def busy_seconds(self, start: float = -np.inf, end: float = np.inf) -> float:
        """Seconds in [start, end] during which at least one device activity ran."""
        return union_length(np.clip(self.device, start, end))

    def span_rows(self) -> dict[str, dict]:
        """Per named span (summed over its occurrences): wall seconds, GPU-busy seconds, their
        ratio, and the device activities that took longest in it ({name: seconds})."""
        rows = {}
        for name, spans in self.spans.items():
            wall = sum(end - start for start, end in spans)
            busy = sum(self.busy_seconds(start, end) for start, end in spans)
            rows[name] = {"seconds": round(wall, 4), "gpu_busy_seconds": round(busy, 4),
                          "gpu_busy_share": round(busy / wall, 4) if wall > 0 else 0.0, "top_kernels": self._top(spans)}
        return rows

    def _top(self, spans: list[tuple[float, float]]) -> dict[str, float]:
        """The ``TOP_KERNELS`` activity names with the most seconds inside ``spans``."""
        inside = np.zeros(len(self.device))
        for start, end in spans:
            inside += np.maximum(np.minimum(self.device[:, 1], end) - np.maximum(self.device[:, 0], start), 0.0)
        totals: dict[str, float] = {}
        for name, seconds in zip(self.names, inside):
            if seconds > 0:
                totals[name] = totals.get(name, 0.0) + float(seconds)
        return {name: round(t, 4) for name, t in sorted(totals.items(), key=lambda kv: -kv[1])[:TOP_KERNELS]}


def union_length(intervals: np.ndarray) -> float:
    """Total length covered by the union of ``intervals`` (N, 2) [start, end]."""
    intervals = np.asarray(intervals, dtype=np.float64).reshape(-1, 2)
    intervals = intervals[intervals[:, 1] > intervals[:, 0]]
    if not len(intervals):
        return 0.0
    intervals = intervals[np.argsort(intervals[:, 0], kind="stable")]
    reach = np.maximum.accumulate(intervals[:, 1])
    # an interval starts a new covered run where it begins after everything before it has ended
    new = np.concatenate([[True], intervals[1:, 0] > reach[:-1]])
    run = np.cumsum(new) - 1
    starts = intervals[new, 0]
    ends = np.zeros(len(starts))
    np.maximum.at(ends, run, intervals[:, 1])
    return float((ends - starts).sum())


@contextlib.contextmanager
def traced() -> Iterator[list[Trace]]:
    """Profile the block (host spans and CUDA activity); the list it yields holds the block's
    :class:`Trace` once the block ends."""
    from torch.profiler import ProfilerActivity, profile

    out: list[Trace] = []
    with profile(activities=[ProfilerActivity.CPU, ProfilerActivity.CUDA]) as prof:
        yield out
    device, names, spans = [], [], {}
    for event in prof.profiler.kineto_results.events():
        start, end = event.start_ns() * 1e-9, (event.start_ns() + event.duration_ns()) * 1e-9
        # the profiler mirrors each host span onto the GPU's timeline as a user annotation: a
        # range, not work the device did
        if event.device_type().name == "CUDA" and not event.is_user_annotation():
            device.append((start, end))
            names.append(event.name())
        elif event.name().startswith(SPAN_PREFIX):
            spans.setdefault(event.name()[len(SPAN_PREFIX):], []).append((start, end))
    out.append(Trace(np.array(device, dtype=np.float64).reshape(-1, 2), names, spans))


def span(name: str) -> contextlib.AbstractContextManager:
    """A host span named ``name`` in any trace being recorded."""
    from torch.profiler import record_function

    return record_function(SPAN_PREFIX + name)
