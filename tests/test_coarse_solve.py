"""The drape's two-level PCG (``tailor_warp.sim.coarse_solve``): its coarse block against the system
matrix's sum, its solve against scipy's direct solve, and a cloth in free fall against Newton's own
PCG run to convergence; Newton's Jacobi PCG at the drape's 10 iterations misses both by far."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import scipy.sparse
import scipy.sparse.linalg
import warp as wp

from tailor_warp.sim import fabric_named
from tailor_warp.sim.coarse_solve import SUM_THREADS, _sum_by_garment
from tailor_warp.sim.drape import GRAVITY, Cloth, DrapeSettings, _solver, build_model, drape


def sheet(count: int, spacing: float) -> Cloth:
    """A flat count x count cotton sheet in the XY plane, resting on its own flat shape."""
    u, v = np.meshgrid(np.arange(count) * spacing, np.arange(count) * spacing, indexing="ij")
    vertices = np.column_stack([u.ravel(), v.ravel() + 1.0, np.zeros(u.size)])
    index = np.arange(count * count).reshape(count, count)
    a, b, c, d = index[:-1, :-1].ravel(), index[1:, :-1].ravel(), index[1:, 1:].ravel(), index[:-1, 1:].ravel()
    faces = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return Cloth("sheet", vertices, faces, fabric_named("cotton"), pattern=vertices[faces][:, :, :2].copy())


DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() else [])


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("counts", [(7,), (1, 5000, 3, 2500), (SUM_THREADS - 1, 2, SUM_THREADS + 5)])
def test_garment_sums_match_numpy(device, counts):
    """Vectors and 3 x 3 blocks summed per garment as numpy's unbuffered add does, whatever the garments'
    sizes against the thread count (a garment smaller than a stride, one spanning many, one particle)."""
    garment = np.repeat(np.arange(len(counts)), counts).astype(np.int32)
    rng = np.random.default_rng(len(garment))
    threads = min(len(garment), SUM_THREADS)
    for dtype, shape in ((wp.vec3, (3,)), (wp.mat33, (3, 3))):
        values = rng.normal(size=(len(garment), *shape)).astype(np.float32)
        expected = np.zeros((len(counts), *shape))
        np.add.at(expected, garment, values.astype(np.float64))
        sums = wp.zeros(len(counts), dtype=dtype, device=device)
        wp.launch(_sum_by_garment, threads, inputs=[wp.array(values, dtype=dtype, device=device),
                                                    wp.array(garment, dtype=wp.int32, device=device), threads, sums], device=device)
        np.testing.assert_allclose(sums.numpy(), expected, rtol=1e-4, atol=1e-3)


# a one-triangle body 50 m below the sheet: nothing to touch
FAR_BODY = (np.array([[0.0, -50.0, 0.0], [1.0, -50.0, 0.0], [0.0, -50.0, 1.0]]), np.array([[0, 1, 2]]))


def _system(cloth: Cloth, settings: DrapeSettings):
    """Style3D's solver for ``cloth`` and its constant system matrix A0 = M / dt^2 + L, assembled with scipy."""
    model, _ = build_model(*FAR_BODY, [cloth], settings, "cpu")
    solver = _solver(model, settings, [len(cloth.vertices)])
    dt = 1.0 / settings.fps / settings.substeps
    diagonal = solver.pd_diags.numpy().astype(np.float64) + model.particle_mass.numpy() / dt**2
    entries, count = solver.pd_non_diags.nz_ell.numpy(), solver.pd_non_diags.num_nz.numpy()
    rows = [i for i in range(len(count)) for _ in range(count[i])]
    slots = [k for i in range(len(count)) for k in range(count[i])]
    cols = entries["column_index"][slots, rows]
    a0 = scipy.sparse.csr_matrix((entries["value"][slots, rows].astype(np.float64), (rows, cols)), shape=(len(count),) * 2)
    return solver, diagonal, (a0 + scipy.sparse.diags(diagonal)).tocsc()


@pytest.mark.parametrize("coarse", [True, False])
def test_the_solve_converges_where_jacobi_alone_does_not(coarse):
    cloth = sheet(40, 0.01)
    solver, diagonal, a0 = _system(cloth, replace(DrapeSettings(), coarse_correction=coarse))
    rng = np.random.default_rng(0)
    b = np.zeros((a0.shape[0], 3))
    b[:, 1] = -1e-3 * (1.0 + 0.1 * rng.random(a0.shape[0]))  # a near-uniform pull, as gravity is: the mode Jacobi CG converges slowest
    expected = scipy.sparse.linalg.spsolve(a0, b)
    inverse = wp.array((np.eye(3)[None] / diagonal[:, None, None]).astype(np.float32), dtype=wp.mat33)
    x = wp.zeros(a0.shape[0], dtype=wp.vec3)
    solver.linear_solver.solve(solver.pd_non_diags, wp.array(diagonal.astype(np.float32), dtype=float), None,
                               wp.array(b.astype(np.float32), dtype=wp.vec3), inverse, x, 10)
    error = np.linalg.norm(x.numpy() - expected) / np.linalg.norm(expected)
    if coarse:
        # the coarse block is P^T A P for the sheet's translation: the sum of all of A0's entries, per axis
        block = np.linalg.inv(solver.linear_solver.inverse_blocks.numpy()[0].astype(np.float64))
        assert np.allclose(block, a0.sum() * np.eye(3), rtol=1e-3, atol=1e-3 * a0.sum())
        assert error < 0.02, error
    else:  # Newton's Jacobi PCG: its 10 iterations (the drape's) leave most of the pull unsolved
        assert error > 0.5, error


def test_a_cloth_falls_as_the_converged_solve_lets_it():
    """A sheet far from the body falls as Newton's own PCG lets it when run to convergence (300
    iterations); with its 10 Jacobi iterations alone it hangs in the air (the finding the coarse
    correction answers). Style3D's integrator loses a few percent of the exact fall: the reference
    is the converged solver, not the formula."""
    settings = replace(DrapeSettings(), frames=10, stop_when_settled=False, air_damping=0.0, gravity_ramp_frames=0,
                       self_contact=False, min_full_gravity_frames=0, settle_frames=1, verify_frames=1)

    def fall(**change) -> float:
        y = drape(*FAR_BODY, [sheet(30, 0.01)], replace(settings, **change), progress=False).positions[0][:, :, 1].mean(axis=1)
        return float(y[0] - y[-1])

    converged = fall(coarse_correction=False, linear_iterations=300)
    assert converged > 0.9 * GRAVITY * (10 / settings.fps) ** 2 / 2
    assert fall() == pytest.approx(converged, rel=0.01)
    assert fall(coarse_correction=False) < 0.2 * converged
