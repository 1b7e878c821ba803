"""How much of a span of wall time the GPU was busy, from a profiler's trace.

A step is launch-bound when the GPU idles between the host's launches; the share of wall time
the device spends in kernels, copies and memsets says which side limits it. torch's profiler
(Kineto, over CUPTI) records every device activity of the process: torch's own kernels, Warp's
and Newton's, those replayed from CUDA graphs, copies and memsets alike. Activities on several
streams overlap, so busy time is the length of the union of their intervals, not their sum.

Spans are named on the host with ``torch.profiler.record_function`` (:func:`span`): ``generate``
names each stage ``tailor:STAGE``, the fit its iterations and its report, and the trace's record
of each gives its interval on the same clock as the device activities.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass

import numpy as np

from tailor_warp.errors import InvalidParameterError

SPAN_PREFIX = "tailor:"
DEVICE_WORK = ("kernel", "gpu_memcpy", "gpu_memset")  # Kineto's activity types of work the device does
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
    # an interval starts a new covered run where it begins after everything before it has ended;
    # a run ends where the reach stands at its last interval
    new = np.concatenate([[True], intervals[1:, 0] > reach[:-1]])
    last = np.concatenate([new[1:], [True]])
    return float((reach[last] - intervals[new, 0]).sum())


def trace_of(events: Iterable) -> Trace:
    """The :class:`Trace` of Kineto events (``torch.profiler.profile().profiler.kineto_results.events()``).

    Device work is the CUDA events of kind kernel, memcpy and memset. Spans are the host's
    ``tailor:`` ranges; the profiler also mirrors each of them onto the GPU's timeline (a
    ``gpu_user_annotation`` from its first kernel to its last), which is neither work nor a span.
    """
    device, names, spans = [], [], {}
    for event in events:
        start, end = event.start_ns() * 1e-9, (event.start_ns() + event.duration_ns()) * 1e-9
        kind = event.device_type().name
        if kind == "CUDA" and _is_device_work(event):
            device.append((start, end))
            names.append(event.name())
        elif kind == "CPU" and event.name().startswith(SPAN_PREFIX):
            spans.setdefault(event.name()[len(SPAN_PREFIX):], []).append((start, end))
    return Trace(np.array(device, dtype=np.float64).reshape(-1, 2), names, spans)


def _is_device_work(event) -> bool:
    """Whether a CUDA event is a kernel, memcpy or memset. A torch without ``activity_type`` on its
    events (2.11 has none) tells only the profiler's user annotations apart; they are the CUDA
    events that are not work."""
    if hasattr(event, "activity_type"):
        return event.activity_type() in DEVICE_WORK
    return not event.is_user_annotation()


@contextlib.contextmanager
def traced() -> Iterator[list[Trace]]:
    """Profile the block (host spans and CUDA activity); the list it yields holds the block's
    :class:`Trace` once the block ends. Needs torch with CUDA: on a CPU build the profiler sees no
    device, and every share would read 0."""
    from torch.profiler import ProfilerActivity, profile

    check_traceable()
    out: list[Trace] = []
    with profile(activities=[ProfilerActivity.CPU, ProfilerActivity.CUDA]) as prof:
        yield out
    out.append(trace_of(prof.profiler.kineto_results.events()))


def check_traceable(device: str = "cuda") -> None:
    """Raise unless a trace can see ``device``'s work: a CUDA device, and torch built with CUDA."""
    import torch

    if not device.startswith("cuda"):
        raise InvalidParameterError(f"a GPU busy trace measures a CUDA device: got {device!r}, expected cuda or cuda:N")
    if not torch.cuda.is_available():
        raise InvalidParameterError("a GPU busy trace needs torch with CUDA: this torch sees no CUDA device")


def span(name: str) -> contextlib.AbstractContextManager:
    """A host span named ``name`` in any trace being recorded. Without torch imported no trace
    can be recording, so the span costs nothing; with it, a ``record_function`` costs about a
    microsecond while no profiler runs."""
    if "torch" not in sys.modules:
        return contextlib.nullcontext()
    from torch.profiler import record_function

    return record_function(SPAN_PREFIX + name)
