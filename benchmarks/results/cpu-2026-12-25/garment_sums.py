"""The coarse correction's per-garment sum on this CPU: the strided runs of ``coarse_solve._sum_by_garment``
against the one atomic add a particle it replaced (e7922d0), 20,000 particles in two garments, mean of 2,000
launches each after a warm-up. Output: garment_sums.txt."""
import time

import numpy as np
import warp as wp

from tailor_warp.sim.coarse_solve import SUM_THREADS, _sum_by_garment


@wp.kernel
def _atomic_per_particle(r: wp.array[wp.vec3], garment: wp.array[wp.int32], coarse: wp.array[wp.vec3]):
    i = wp.tid()
    wp.atomic_add(coarse, garment[i], r[i])


n = 20000
garment = wp.array(np.repeat([0, 1], [8000, 12000]).astype(np.int32), dtype=wp.int32)
r = wp.array(np.random.default_rng(0).random((n, 3)).astype(np.float32), dtype=wp.vec3)
sums = wp.zeros(2, dtype=wp.vec3)
threads = min(n, SUM_THREADS)
launches = {"one atomic add a particle": lambda: wp.launch(_atomic_per_particle, n, inputs=[r, garment, sums]),
            "strided runs (_sum_by_garment)": lambda: wp.launch(_sum_by_garment, threads, inputs=[r, garment, threads, sums])}
for launch in launches.values():
    launch()
for name, launch in launches.items():
    started = time.perf_counter()
    for _ in range(2000):
        launch()
    wp.synchronize()
    print(f"{name}: {(time.perf_counter() - started) / 2000 * 1e6:.1f} us a launch")
