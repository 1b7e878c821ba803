"""Test the GPU's busy time read from a profiler trace (tailor_warp.gpu_busy).

The interval union against a rasterised count on a fine grid; the spans and the device activity
of a real trace on CUDA, where a Warp kernel runs inside one span and the host sleeps in another.
"""

from __future__ import annotations

import time

import numpy as np
import pytest

from tailor_warp.errors import InvalidParameterError
from tailor_warp.gpu_busy import Trace, check_traceable, span, trace_of, traced, union_length


def _rasterised(intervals: np.ndarray, step: float) -> float:
    """Covered length by counting grid cells whose centre lies in some interval."""
    centres = np.arange(intervals.min(), intervals.max(), step) + step / 2
    covered = ((centres[:, None] >= intervals[:, 0]) & (centres[:, None] < intervals[:, 1])).any(axis=1)
    return covered.sum() * step


def test_union_length_counts_overlaps_once():
    rng = np.random.default_rng(3)
    starts = np.round(rng.uniform(0.0, 10.0, 40), 2)  # on the grid, so the raster is exact
    intervals = np.stack([starts, starts + np.round(rng.uniform(0.0, 0.8, 40), 2)], axis=1)
    expected = _rasterised(intervals, 0.001)
    assert union_length(intervals) == pytest.approx(expected, abs=1e-9)
    assert union_length(intervals) < np.diff(intervals, axis=1).sum()  # the random intervals do overlap
    assert union_length(intervals[::-1]) == pytest.approx(expected, abs=1e-9)  # any order
    assert union_length(np.zeros((0, 2))) == 0.0


def test_busy_time_is_clipped_to_the_span_asked_for():
    trace = Trace(np.array([[0.0, 2.0], [1.0, 3.0], [5.0, 6.0]]), ["a", "b", "a"],
                  {"stage": [(0.5, 1.5), (5.5, 7.0)], "idle": [(3.5, 4.5)]})
    assert trace.busy_seconds() == pytest.approx(4.0)
    assert trace.busy_seconds(2.5, 5.5) == pytest.approx(1.0)
    rows = trace.span_rows()
    # "a" runs 1.0 s inside the first occurrence and 0.5 s inside the second, "b" 0.5 s
    assert rows["stage"] == {"seconds": 2.5, "gpu_busy_seconds": 1.5, "gpu_busy_share": 0.6, "top_kernels": {"a": 1.5, "b": 0.5}}
    assert rows["idle"]["gpu_busy_seconds"] == 0.0 and rows["idle"]["top_kernels"] == {}


class _OlderEvent:
    """A Kineto event as ``trace_of`` reads it from a torch without ``activity_type`` (2.11), which
    tells only user annotations apart."""

    def __init__(self, name, device, activity, start_s, end_s):
        self._name, self._device, self._activity = name, device, activity
        self._start, self._duration = int(start_s * 1e9), int((end_s - start_s) * 1e9)

    def name(self):
        return self._name

    def device_type(self):
        return type("DeviceType", (), {"name": self._device})

    def is_user_annotation(self):
        return self._activity in ("user_annotation", "gpu_user_annotation")

    def start_ns(self):
        return self._start

    def duration_ns(self):
        return self._duration


class _Event(_OlderEvent):
    """A Kineto event of a torch that names each event's activity."""

    def activity_type(self):
        return self._activity


@pytest.mark.parametrize("event", [_Event, _OlderEvent])
def test_the_profilers_gpu_copy_of_a_span_is_neither_work_nor_a_span(event):
    events = [
        event("tailor:fit", "CPU", "user_annotation", 1.0, 3.0),
        event("tailor:fit", "CUDA", "gpu_user_annotation", 1.2, 2.9),  # from its first kernel to its last
        event("cudaLaunchKernel", "CPU", "cuda_runtime", 1.1, 1.1001),
        event("step_kernel", "CUDA", "kernel", 1.2, 1.3),
        event("Memcpy DtoH (Device -> Pinned)", "CUDA", "gpu_memcpy", 2.8, 2.9),
        event("aten::add", "CPU", "cpu_op", 1.5, 1.6),
    ]
    trace = trace_of(events)
    assert trace.spans == {"fit": [(1.0, 3.0)]}
    assert trace.names == ["step_kernel", "Memcpy DtoH (Device -> Pinned)"]
    row = trace.span_rows()["fit"]
    assert row["seconds"] == pytest.approx(2.0) and row["gpu_busy_seconds"] == pytest.approx(0.2)


def test_where_torch_names_the_activity_only_kernels_copies_and_memsets_are_work():
    """A CUDA event that is neither work nor an annotation (a synchronisation) is not counted."""
    trace = trace_of([_Event("tailor:fit", "CPU", "user_annotation", 0.0, 1.0),
                      _Event("cudaStreamSynchronize", "CUDA", "cuda_sync", 0.2, 0.9),
                      _Event("step_kernel", "CUDA", "kernel", 0.1, 0.2)])
    assert trace.names == ["step_kernel"] and trace.span_rows()["fit"]["gpu_busy_seconds"] == pytest.approx(0.1)


def test_a_trace_needs_a_cuda_device_and_torch_built_for_it():
    with pytest.raises(InvalidParameterError, match="measures a CUDA device: got 'cpu'"):
        check_traceable("cpu")
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        with pytest.raises(InvalidParameterError, match="needs torch with CUDA"):
            check_traceable("cuda:0")


def test_a_trace_sees_a_warp_kernel_inside_its_span_and_none_while_the_host_sleeps():
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        pytest.skip("needs CUDA")
    import warp as wp

    @wp.kernel
    def spin(x: wp.array(dtype=float), rounds: int):
        i = wp.tid()
        v = x[i]
        for _ in range(rounds):
            v = wp.sin(v) + 1.0
        x[i] = v

    x = wp.zeros(1 << 20, dtype=float, device="cuda:0")
    wp.launch(spin, x.shape, inputs=[x, 10], device="cuda:0")  # compiled and loaded before the trace
    wp.synchronize_device("cuda:0")
    with traced() as out:
        with span("work"):
            started = time.perf_counter()
            for _ in range(20):
                wp.launch(spin, x.shape, inputs=[x, 2000], device="cuda:0")
            wp.synchronize_device("cuda:0")
            wall = time.perf_counter() - started
        with span("idle"):
            time.sleep(0.05)
        with span("gap"):  # two short kernels 50 ms apart: the profiler's annotation of the span covers the gap
            wp.launch(spin, x.shape, inputs=[x, 10], device="cuda:0")
            wp.synchronize_device("cuda:0")
            time.sleep(0.05)
            wp.launch(spin, x.shape, inputs=[x, 10], device="cuda:0")
            wp.synchronize_device("cuda:0")
    rows = out[0].span_rows()
    assert len(out[0].spans["work"]) == 1 and rows["work"]["seconds"] == pytest.approx(wall, rel=0.2, abs=0.002), rows
    assert rows["gap"]["gpu_busy_share"] < 0.2, rows  # work the device did, not the annotation's range
    assert rows["work"]["gpu_busy_share"] > 0.5, rows
    assert "spin" in next(iter(rows["work"]["top_kernels"])), rows  # Warp's kernel name carries its Python name
    assert rows["idle"]["gpu_busy_seconds"] < 0.002, rows
    assert 0.04 < rows["idle"]["seconds"] < 0.5, rows
