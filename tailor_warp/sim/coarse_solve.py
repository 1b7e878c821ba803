"""Style3D's global solve with a coarse correction: two-level preconditioned conjugate gradients.

Each of Style3D's nonlinear iterations solves ``A dx = b`` with ``A = M / dt^2 + L + H``: the
particles' masses, the constant projective-dynamics stiffness ``L`` of stretch and bending, and
the contact Hessian's diagonal ``H`` (body contact, friction and self-contact). Newton solves it by
conjugate gradients with a Jacobi preconditioner for a fixed number of iterations. On cloth ``L``
dwarfs ``M / dt^2`` (stiff fabric, light particles, short steps: about 10^5 to 1 on the demo's
trousers), and the mode Jacobi CG converges slowest is the smoothest one, the garment translating
as a whole, which is what gravity drives. With the drape's ten iterations a garment far from the
body fell 0.15 % as far as it should: an unconverged solve holds a garment up as if it were glued
in place, and the rest a drape finds is the solver's, not the physics'
(``benchmarks/results/cpu-2026-12-24-d/``).

The coarse correction is the two-level additive preconditioner

    z = D^-1 r + P (P^T A P)^-1 P^T r

with ``D`` Newton's block diagonal and ``P`` the translation of each garment (the particles of one
garment moving together, per axis). ``P^T A P`` is one 3 x 3 block per garment: the sum of ``A``'s
rows of its particles, that is its mass over the step squared plus every contact Hessian block on
it (``L`` moves nothing under a translation). Built from the current contacts at every solve, it
knows what holds the garment: a garment resting on the body is stiff along the contact normals and
free along the skin up to its friction, so the correction moves it as physics would. A coarse
space of patches without the contacts would push patches pinned by contact freely and make the
cloth jump. The preconditioner is symmetric positive definite, so CG stays CG. Everything is a
Warp kernel on fixed buffers: a captured CUDA graph replays it.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import warp as wp
from newton._src.solvers.style3d.linear_solver import PcgSolver  # Newton exports no name for Style3D's PCG

# threads of a garment sum (``_sum_by_garment``): each adds a few particles' values up, then into the garment's
# slot once per run of one garment it met
SUM_THREADS = 2048


@wp.kernel
def _sum_by_garment(values: wp.array(dtype=Any), garment: wp.array[wp.int32], threads: int, sums: wp.array(dtype=Any)):
    """``sums[g]`` += every ``values[i]`` of garment ``g``, for particles numbered garment by garment.

    Thread ``t`` takes particles ``t, t + threads, ...``, which reach each garment in one run, and adds a
    run's sum once: one atomic add a particle into the garments' few slots would serialise the whole
    launch on those addresses on a GPU."""
    i = wp.tid()
    n = values.shape[0]
    if i >= n:
        return
    g = garment[i]
    run = values[i]
    i += threads
    while i < n:
        if garment[i] != g:
            wp.atomic_add(sums, g, run)
            g = garment[i]
            run = values[i]
        else:
            run = run + values[i]
        i += threads
    wp.atomic_add(sums, g, run)


@wp.kernel
def _block_rows(diagonal: wp.array[float], off_diagonal_sum: wp.array[float], contact: wp.array[wp.mat33],
                rows: wp.array[wp.mat33]):
    i = wp.tid()
    rows[i] = (diagonal[i] + off_diagonal_sum[i]) * wp.identity(3, dtype=float) + contact[i]


@wp.kernel
def _invert_blocks(blocks: wp.array[wp.mat33]):
    g = wp.tid()
    blocks[g] = wp.inverse(blocks[g])


@wp.kernel
def _jacobi_and_coarse(inv_diagonal: wp.array[wp.mat33], r: wp.array[wp.vec3], garment: wp.array[wp.int32],
                       inverse_blocks: wp.array[wp.mat33], coarse_r: wp.array[wp.vec3], z: wp.array[wp.vec3]):
    i = wp.tid()
    g = garment[i]
    z[i] = inv_diagonal[i] * r[i] + inverse_blocks[g] * coarse_r[g]


class TwoLevelPcg(PcgSolver):
    """Newton's Style3D PCG with the garments' translations added to its Jacobi preconditioner.

    Installed as ``SolverStyle3D.linear_solver``; ``solve`` keeps Newton's signature and loop, and
    only the preconditioner step differs. ``garment`` (N,) numbers each particle's garment. The
    contact Hessian's diagonal is the one Style3D's collision handler fills before each solve.
    """

    def __init__(self, solver, garment: np.ndarray):
        super().__init__(len(garment), solver.device)
        ell = solver.pd_non_diags
        count = ell.num_nz.numpy()
        entries = ell.nz_ell.numpy()  # (max neighbours, N) of (column_index, value); row i holds count[i] of them
        held = np.arange(entries.shape[0])[:, None] < count[None, :]
        self.off_diagonal_sum = wp.array(np.where(held, entries["value"], 0.0).sum(axis=0).astype(np.float32), dtype=float,
                                         device=self.device)
        self.garment = wp.array(np.asarray(garment, dtype=np.int32), dtype=wp.int32, device=self.device)
        garments = int(np.max(garment)) + 1
        self.contact_hessian = solver.collision.contact_hessian_diags
        self.inverse_blocks = wp.zeros(garments, dtype=wp.mat33, device=self.device)
        self.coarse_r = wp.zeros(garments, dtype=wp.vec3, device=self.device)
        self.block_rows = wp.zeros(len(garment), dtype=wp.mat33, device=self.device)
        self.sum_threads = min(len(garment), SUM_THREADS)

    def sum_by_garment(self, values: wp.array, sums: wp.array) -> None:
        """``sums`` (zeroed here) of ``values`` (N,) over each garment's particles."""
        sums.zero_()
        wp.launch(_sum_by_garment, self.sum_threads, inputs=[values, self.garment, self.sum_threads, sums], device=self.device)

    def solve(self, A_non_diag, A_diag, x0, b, inv_M, x1, iterations, additional_multiplier=None):
        wp.launch(_block_rows, self.dim, inputs=[A_diag, self.off_diagonal_sum, self.contact_hessian, self.block_rows],
                  device=self.device)
        self.sum_by_garment(self.block_rows, self.inverse_blocks)
        wp.launch(_invert_blocks, self.inverse_blocks.shape[0], inputs=[self.inverse_blocks], device=self.device)
        super().solve(A_non_diag, A_diag, x0, b, inv_M, x1, iterations, additional_multiplier)

    def step2_update_z(self, inv_M):
        self.sum_by_garment(self.r, self.coarse_r)
        wp.launch(_jacobi_and_coarse, self.dim, inputs=[inv_M, self.r, self.garment, self.inverse_blocks, self.coarse_r, self.z],
                  device=self.device)


__all__ = ["TwoLevelPcg"]
