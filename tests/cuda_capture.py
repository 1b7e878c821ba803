"""A check the CUDA stream tests share: whether a graph capture can begin on a device's current stream."""

from __future__ import annotations

import warp as wp


@wp.kernel
def _count(counter: wp.array(dtype=wp.int32)):
    wp.atomic_add(counter, 0, 1)


def captured_launch_runs(device: str) -> bool:
    """Whether one launch captured on ``device``'s current stream and replayed from its graph ran once.

    Raises Warp's error when the capture cannot begin (the device left on the null stream)."""
    counter = wp.zeros(1, dtype=wp.int32, device=device)
    with wp.ScopedCapture(device=device) as capture:
        wp.launch(_count, 1, inputs=[counter], device=device)
    wp.capture_launch(capture.graph)
    return int(counter.numpy()[0]) == 1
