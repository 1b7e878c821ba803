"""Device names: every stage takes ``device="cpu" | "cuda" | "cuda:N"`` (default: CUDA if Warp sees one).

Warp work stays on one thread: a CUDA device's current Warp stream is process state, not per
thread. ``wp.ScopedStream`` (``array.numpy()`` enters one on the null stream) saves it on entry and
restores it on exit, so two threads interleaving those scopes can leave the device on the null
stream, where no graph capture can begin ("unknown stream"). Stages that use threads (the texture
maps, the previews' shading) run their Warp work on the calling thread and hand only numpy work to
the pool.
"""

from __future__ import annotations

import warp as wp

from tailor_warp.errors import InvalidParameterError


def resolve_device(device: str | None = None) -> str:
    """The Warp device name to run on: ``device`` checked, or the default when it is ``None``."""
    wp.init()
    if device is None:
        return "cuda:0" if wp.is_cuda_available() else "cpu"
    name = str(device)
    if name == "cuda":
        name = "cuda:0"
    available = [str(d) for d in wp.get_devices()]
    if name not in available:
        raise InvalidParameterError(f"device {device!r} is not available: expected one of {', '.join(available)}")
    return name
