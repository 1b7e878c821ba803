"""Fit iterations replayed from one CUDA graph.

On CUDA a fit iteration is about a hundred short kernels (the Poisson solve, sampling, every loss
forward and backward, Adam), and launching them one by one from Python through autograd costs
more than running them. :func:`graph_steps` runs a few iterations eagerly (kernels load, torch's
allocator and autograd settle), captures the next one with ``torch.cuda.graph`` (Warp's launches
go onto torch's capturing stream) and replays it for the rest. A replay reruns exactly the
captured kernels on the captured buffers, so a step is capturable when it

- reads nothing back to the host (no ``.item()``, no boolean-mask indexing, no Python branch on
  a tensor) and copies nothing from the host;
- allocates only through torch (its graph pool keeps the buffers), keeping Warp objects such as
  mirror grids alive across replays;
- takes whatever changes per iteration from device tensors: the iteration counter here, which
  the step advances itself (the sampling seed comes from it);
- solves with a capturable Poisson system (``PoissonSystem.capturable``) and an Adam built with
  ``capturable=True``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import TypeVar

import torch
import warp as wp

# eager iterations before the capture; torch's whole-network example warms up for 3
WARMUP_ITERATIONS = 3

Outputs = TypeVar("Outputs")  # what a step returns: tensors, in any container


def graph_steps(step: Callable[[torch.Tensor], Outputs], iterations: int, device: str) -> Iterator[Outputs]:
    """The outputs of ``iterations`` calls of ``step(counter)``, one per iteration.

    ``counter`` is a 0-d int64 tensor on ``device`` holding the iteration's index, which ``step``
    must not change; it is advanced after each call. The first ``WARMUP_ITERATIONS`` run eagerly on
    a side stream, the rest replay one captured CUDA graph: each replay overwrites the outputs of
    the one before, so read them (or copy them) before asking for the next.
    """
    counter = torch.zeros((), dtype=torch.int64, device=device)

    def advancing() -> Outputs:
        out = step(counter)
        counter.add_(1)
        return out

    warmup = min(WARMUP_ITERATIONS, iterations)
    side = torch.cuda.Stream(device=device)
    side.wait_stream(torch.cuda.current_stream(device))
    with torch.cuda.stream(side):
        for _ in range(warmup):
            yield advancing()
    torch.cuda.current_stream(device).wait_stream(side)
    if warmup == iterations:
        return
    wp.synchronize_device(wp.device_from_torch(device))  # BVHs built on Warp's own stream are done
    graph = torch.cuda.CUDAGraph()
    with torch.cuda.graph(graph):
        outputs = advancing()
    for _ in range(iterations - warmup):
        graph.replay()
        yield outputs
