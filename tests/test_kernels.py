"""Tests of the Warp kernel core (tailor_warp.kernels): values against independent references
(numpy, SciPy, libigl, brute force) and gradients against finite differences, on CPU and, where
Warp and torch both see one, on CUDA.

Precision: NJF, sampling and the regularizers run in float64 and are checked with
``torch.autograd.gradcheck``. Warp's mesh BVH and the mirror grid are float32 only, so the collision,
blocking and symmetry losses are float32 and checked with central differences of step 1e-3
against a 2 % tolerance: float32 round-off in a loss of size ~1 is ~1e-7, i.e. ~1e-4 of a
difference of size h = 1e-3, and the curvature term of the central difference is O(h^2).
"""

import igl
import numpy as np
import pytest
import scipy.sparse as sp
import torch
import trimesh
import warp as wp
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from tailor_warp import kernels as K
from tailor_warp.errors import InvalidMeshError, InvalidParameterError

wp.config.log_level = wp.LOG_WARNING  # module-load lines would drown the test output
wp.init()
DEVICES = ["cpu"] + (["cuda:0"] if wp.is_cuda_available() and torch.cuda.is_available() else [])
SEEDS = [0, 1, 2]


# ------------------------------------------------------------------------------- test meshes


def sphere(subdivisions: int = 2, radius: float = 1.0, center=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    m = trimesh.creation.icosphere(subdivisions, radius)
    return np.asarray(m.vertices) + np.asarray(center), np.asarray(m.faces)


def tube(rings: int = 6, segments: int = 12, radius: float = 0.3, height: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder (a skirt): two boundary loops."""
    angle = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    y = np.linspace(0, height, rings)
    v = np.stack([np.tile(radius * np.cos(angle), rings), np.repeat(y, segments), np.tile(radius * np.sin(angle), rings)], axis=1)
    faces = []
    for r in range(rings - 1):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            faces += [(a, c, b), (b, c, d)]
    return v, np.asarray(faces)


def two_components() -> tuple[np.ndarray, np.ndarray]:
    v1, f1 = sphere(1, 0.5)
    v2, f2 = tube(4, 8)
    return np.concatenate([v1, v2 + [2.0, 0.0, 0.0]]), np.concatenate([f1, f2 + len(v1)])


def jittered(v: np.ndarray, seed: int, scale: float = 0.02) -> np.ndarray:
    return v + np.random.default_rng(seed).normal(scale=scale, size=v.shape)


MESHES = {"closed sphere": lambda: sphere(3), "open tube": lambda: tube(10, 24), "two components": two_components}


def component_labels(faces: np.ndarray) -> np.ndarray:
    return csgraph.connected_components(igl.adjacency_matrix(faces), directed=False)[1]


def component_centered(v: np.ndarray, faces: np.ndarray) -> np.ndarray:
    labels = component_labels(faces)
    out = v.copy()
    for c in np.unique(labels):
        out[labels == c] -= v[labels == c].mean(axis=0)
    return out


# ------------------------------------------------------------------------------------------ NJF


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", list(MESHES))
def test_njf_round_trip_recovers_vertices_up_to_translation(name, device):
    v, f = MESHES[name]()
    system = K.poisson_system(v, f, device, torch.float64)
    assert system.capturable == device.startswith("cuda")  # "auto": the dense inverse on CUDA
    rng = np.random.default_rng(3)
    # a smooth non-rigid deformation plus a different translation per component
    target = v + 0.1 * np.sin(3 * v[:, [1, 2, 0]]) + rng.normal(size=3)
    t = torch.as_tensor(target, device=device)
    back = K.vertices_from_jacobians(system, K.jacobians_from_vertices(system, t)).cpu().numpy()
    expected = component_centered(target, f)
    error = np.linalg.norm(component_centered(back, f) - expected) / np.linalg.norm(expected)
    assert error < 1e-6
    # the translation kept is the template's: each component's centroid stays put
    labels = component_labels(f)
    for c in np.unique(labels):
        np.testing.assert_allclose(back[labels == c].mean(0), v[labels == c].mean(0), atol=1e-9)


def test_jacobians_match_igl_gradient_operator():
    v, f = sphere(2)
    v = jittered(v, 0)
    system = K.poisson_system(v, f, "cpu", torch.float64)
    jac = K.jacobians_from_vertices(system, torch.as_tensor(v)).numpy()  # J[f][c][d] = dPhi_c/dx_d
    g = igl.grad(v, f)  # rows: all faces' x, then y, then z
    reference = np.stack([g[d * len(f) : (d + 1) * len(f)] @ v for d in range(3)], axis=2)  # [f, c, d]
    np.testing.assert_allclose(jac, reference, atol=1e-10)


@pytest.mark.parametrize("solver", ["cholespy", "dense"])
def test_poisson_solve_is_the_area_weighted_least_squares_solution(solver):
    """For Jacobians that no mesh has, the result minimizes sum_f A_f |G_f Phi - J_f|^2 (dense lstsq)."""
    v, f = two_components()
    system = K.poisson_system(v, f, "cpu", torch.float64, solver=solver)
    assert (system.inverse is not None) == (solver == "dense") and (system.factor is not None) == (solver == "cholespy")
    rng = np.random.default_rng(5)
    jac = rng.normal(size=(len(f), 3, 3))
    phi = K.vertices_from_jacobians(system, torch.as_tensor(jac)).numpy()
    g = igl.grad(v, f).toarray()
    w = np.sqrt(np.tile(igl.doublearea(v, f) / 2, 3))[:, None]
    rhs = np.concatenate([jac[:, :, d] for d in range(3)])  # rows of direction d, columns coords
    lsq = np.linalg.lstsq(w * g, w * rhs, rcond=None)[0]
    np.testing.assert_allclose(component_centered(phi, f), component_centered(lsq, f), atol=1e-8)


@pytest.mark.parametrize("solver", ["cholespy", "dense"])
@pytest.mark.parametrize("seed", SEEDS)
def test_njf_gradients_match_finite_differences(seed, solver):
    v, f = two_components()
    v = jittered(v, seed)
    system = K.poisson_system(v, f, "cpu", torch.float64, solver=solver)
    rng = np.random.default_rng(seed)
    verts = torch.as_tensor(v + rng.normal(scale=0.05, size=v.shape)).requires_grad_()
    assert torch.autograd.gradcheck(lambda x: K.jacobians_from_vertices(system, x), (verts,))
    jac = K.jacobians_from_vertices(system, verts.detach()) + torch.as_tensor(rng.normal(scale=0.1, size=(len(f), 3, 3)))
    weights = torch.as_tensor(rng.normal(size=v.shape))
    assert torch.autograd.gradcheck(lambda j: (K.vertices_from_jacobians(system, j) * weights).sum(), (jac.requires_grad_(),))


def test_njf_float32_round_trip():
    v, f = tube(20, 40)
    system = K.poisson_system(v, f, "cpu", torch.float32)
    t = torch.as_tensor(v, dtype=torch.float32)
    back = K.vertices_from_jacobians(system, K.jacobians_from_vertices(system, t))
    assert back.dtype == torch.float32
    assert np.linalg.norm(back.numpy() - v) / np.linalg.norm(v) < 1e-5


def test_degenerate_and_malformed_templates_are_rejected():
    v, f = sphere(1)
    v[f[0, 1]] = v[f[0, 0]]  # collapse an edge: zero-area faces
    with pytest.raises(InvalidMeshError, match="degenerate"):
        K.poisson_system(v, f, "cpu")
    with pytest.raises(InvalidMeshError, match="index vertices"):
        K.poisson_system(*sphere(1)[:1], np.array([[0, 1, 9999]]), device="cpu")
    with pytest.raises(InvalidParameterError, match="expected"):
        K.poisson_system(*sphere(1), device="cpu", dtype=torch.int32)
    with pytest.raises(InvalidParameterError, match="solver 'lu' is unknown: expected one of auto, cholespy, dense"):
        K.poisson_system(*sphere(1), device="cpu", solver="lu")
    system = K.poisson_system(*sphere(1), device="cpu")
    with pytest.raises(InvalidParameterError, match="shape"):
        K.vertices_from_jacobians(system, torch.zeros(3, 3, 3))


# ------------------------------------------------------------------------------------ sampling


@pytest.mark.parametrize("device", DEVICES)
def test_samples_are_area_weighted_and_on_the_surface(device):
    # two triangles with areas 1 : 3
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 2, 0], [3, 0, 1], [6, 0, 1], [3, 2, 1]], dtype=np.float64)
    v[3:] = v[:3] * [3, 1, 1] + [3, 0, 1]
    f = torch.tensor([[0, 1, 2], [3, 4, 5]], device=device)
    verts = torch.as_tensor(v, device=device)
    points, face_ids, bary = K.sample_surface(verts, f, 200_000, seed=7)
    share = (face_ids == 1).double().mean().item()
    assert abs(share - 0.75) < 0.005  # binomial sd is 0.001
    assert torch.all(bary >= 0) and torch.allclose(bary.sum(1), torch.ones_like(bary[:, 0]))
    np.testing.assert_allclose(bary.mean(0).cpu().numpy(), [1 / 3] * 3, atol=3e-3)  # uniform on a triangle
    expected = (bary[:, :, None] * verts[f[face_ids.long()].long()]).sum(1)
    torch.testing.assert_close(points, expected)


def test_samples_follow_the_seed():
    v, f = sphere(2)
    verts = torch.as_tensor(v)
    a = K.sample_surface(verts, torch.as_tensor(f), 1000, seed=1)[0]
    b = K.sample_surface(verts, torch.as_tensor(f), 1000, seed=1)[0]
    c = K.sample_surface(verts, torch.as_tensor(f), 1000, seed=2)[0]
    assert torch.equal(a, b) and not torch.equal(a, c)
    # a seed a CUDA graph can advance: a device tensor, the same draw as the int (low 31 bits)
    d = K.sample_surface(verts, torch.as_tensor(f), 1000, seed=torch.tensor(1 + 2**31))[0]
    assert torch.equal(a, d)
    with pytest.raises(InvalidParameterError, match="positive"):
        K.sample_surface(verts, torch.as_tensor(f), 0, seed=1)
    with pytest.raises(InvalidParameterError, match="expected one integer"):
        K.sample_surface(verts, torch.as_tensor(f), 10, seed=torch.tensor([1.0]))


@pytest.mark.parametrize("seed", SEEDS)
def test_sample_gradients_match_finite_differences(seed):
    v, f = sphere(1)
    verts = torch.as_tensor(jittered(v, seed)).requires_grad_()
    faces = torch.as_tensor(f)
    # few samples: a finite-difference step must not move a draw across a face boundary of the CDF
    assert torch.autograd.gradcheck(lambda x: K.sample_surface(x, faces, 32, seed)[0], (verts,))


# ----------------------------------------------------------------------------------- collision


def float32_central_difference(loss_of, points: torch.Tensor, h: float = 1e-3) -> np.ndarray:
    grad = np.zeros(points.shape)
    base = points.detach().clone()
    for i in range(points.shape[0]):
        for c in range(3):
            plus, minus = base.clone(), base.clone()
            plus[i, c] += h
            minus[i, c] -= h
            grad[i, c] = (loss_of(plus).item() - loss_of(minus).item()) / (2 * h)
    return grad


def assert_gradient_matches(loss_of, points: torch.Tensor) -> None:
    p = points.clone().requires_grad_()
    loss_of(p).backward()
    fd = float32_central_difference(loss_of, points)
    np.testing.assert_allclose(p.grad.cpu().numpy(), fd, rtol=2e-2, atol=2e-2 * np.abs(fd).max() + 1e-6)
    assert np.abs(fd).max() > 0  # the check exercised something


def points_around(radius: float, spread: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * rng.uniform(radius - spread, radius + spread, size=(n, 1))


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("sign", ["winding", "normal"])
def test_signed_distance_matches_igl_on_a_closed_body(sign, device):
    v, f = sphere(3)
    body = K.body_mesh(v, f, device, sign=sign)
    p = points_around(1.0, 0.5, 2000, 0)
    closest, d = K.closest_points(p, body)
    ref = igl.signed_distance(p, v, f.astype(np.int64), igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER)[0]
    np.testing.assert_array_equal(np.sign(d), np.sign(ref))
    np.testing.assert_allclose(d, ref, atol=1e-5)
    # the closest points lie on the body at distance |d| (not compared to igl's: ties pick either)
    np.testing.assert_allclose(igl.point_mesh_squared_distance(closest, v, f.astype(np.int64))[0], 0.0, atol=1e-10)
    np.testing.assert_allclose(np.linalg.norm(p - closest, axis=1), np.abs(d), atol=1e-5)


@pytest.mark.parametrize("device", DEVICES)
def test_winding_sign_is_robust_on_a_body_with_holes(device):
    v, f = sphere(3)
    top = np.flatnonzero(v[f].mean(1)[:, 1] > 0.9)  # cut a cap: the body is no longer watertight
    f = np.delete(f, top, axis=0)
    body = K.body_mesh(v, f, device, sign="winding")
    p = points_around(1.0, 0.4, 2000, 1)
    p = p[p[:, 1] < 0.6]  # away from the hole, where "inside" is unambiguous
    d = K.signed_distance(p, body)
    ref_sign = np.sign(igl.signed_distance(p, v, f.astype(np.int64), igl.SIGNED_DISTANCE_TYPE_WINDING_NUMBER)[0])
    np.testing.assert_array_equal(np.sign(d), ref_sign)
    np.testing.assert_array_equal(d < 0, np.linalg.norm(p, axis=1) < 1.0)
    # libigl's winding-number mode reports a different magnitude on open meshes; its plain
    # point-to-mesh distance is the reference for the magnitude
    unsigned = np.sqrt(igl.point_mesh_squared_distance(p, v, f.astype(np.int64))[0])
    np.testing.assert_allclose(np.abs(d), unsigned, atol=1e-5)


@pytest.mark.parametrize("device", DEVICES)
def test_collision_loss_value_matches_igl(device):
    v, f = sphere(3)
    body = K.body_mesh(v, f, device)
    p = points_around(1.0, 0.05, 3000, 2)
    eps = 0.01
    ref = np.maximum(eps - igl.signed_distance(p, v, f.astype(np.int64))[0], 0).mean()
    loss = K.collision_loss(torch.as_tensor(p, dtype=torch.float32, device=device), body, eps)
    assert loss.item() == pytest.approx(ref, rel=1e-4)


@pytest.mark.parametrize("seed", SEEDS)
def test_collision_gradient_matches_finite_differences(seed):
    v, f = sphere(3)
    body = K.body_mesh(v, f, "cpu")
    p = torch.as_tensor(points_around(1.0, 0.2, 12, seed), dtype=torch.float32)
    assert_gradient_matches(lambda x: K.collision_loss(x, body, eps=0.3), p)


def test_collision_alone_pushes_a_sphere_out_of_the_body():
    bv, bf = sphere(3, 1.0)
    body = K.body_mesh(bv, bf, "cpu")
    v, f = sphere(2, 0.4, center=(1.1, 0.0, 0.0))  # partly inside the body
    faces = torch.as_tensor(f)
    verts = torch.tensor(v, dtype=torch.float32, requires_grad=True)
    optimizer = torch.optim.Adam([verts], lr=0.01)
    inside = lambda: (K.signed_distance(K.sample_surface(verts.detach(), faces, 5000, 999)[0].numpy(), body) < 0).mean()
    assert inside() > 0.1
    for step in range(300):
        points = K.sample_surface(verts, faces, 2000, step)[0]
        loss = K.collision_loss(points, body, eps=0.005)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        if step % 10 == 9 and inside() == 0:
            break
    assert inside() == 0


# ------------------------------------------------------------------------------------ blocking


def blocking_reference(p: np.ndarray, cyl: K.Cylinders) -> float:
    total = 0.0
    for e, d, r in zip(cyl.ends, cyl.directions, cyl.radii):
        t = (p - e) @ d
        radial = np.linalg.norm(p - e - t[:, None] * d, axis=1)
        total += (t * ((t > 0) & (radial < r))).sum()
    return total / len(p)


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("seed", SEEDS)
def test_blocking_loss_value_and_gradient(seed, device):
    rng = np.random.default_rng(seed)
    cyl = K.cylinders(rng.normal(size=(3, 3)) * 0.3, rng.normal(size=(3, 3)), rng.uniform(0.2, 0.5, size=3))
    p = rng.normal(size=(400, 3)).astype(np.float32) * 0.6
    loss = K.blocking_loss(torch.as_tensor(p, device=device), cyl)
    assert loss.item() == pytest.approx(blocking_reference(p.astype(np.float64), cyl), rel=1e-5)
    if device == "cpu":
        # the loss jumps at a cylinder's side wall: keep finite differences away from it
        rel = p[:, None, :] - cyl.ends[None]
        t = (rel * cyl.directions[None]).sum(-1)
        radial = np.linalg.norm(rel - t[..., None] * cyl.directions[None], axis=-1)
        smooth = (np.abs(radial - cyl.radii[None]) > 0.01).all(1)
        assert_gradient_matches(lambda x: K.blocking_loss(x, cyl), torch.as_tensor(p[smooth][:40]))


def test_blocking_cylinders_are_checked():
    with pytest.raises(InvalidParameterError, match="radii"):
        K.cylinders([[0, 0, 0]], [[0, 1, 0]], [-1.0])
    with pytest.raises(InvalidParameterError, match="zero"):
        K.cylinders([[0, 0, 0]], [[0, 0, 0]], [1.0])


# ------------------------------------------------------------------------------------ symmetry


def chamfer_brute_force(p: np.ndarray) -> float:
    m = p * [-1, 1, 1]
    d2 = ((m[:, None, :] - p[None, :, :]) ** 2).sum(-1)
    return d2.min(1).mean() + d2.min(0).mean()


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("seed", SEEDS)
def test_symmetry_loss_matches_brute_force(seed, device):
    rng = np.random.default_rng(seed)
    v, f = tube(8, 16)
    surface = K.sample_surface(torch.as_tensor(jittered(v, seed, 0.03)), torch.as_tensor(f), 1500, seed)[0].numpy()
    # a near-symmetric garment, and a lopsided cloud far from its mirror image (the grid must widen)
    for p in (surface, rng.uniform([0.5, 0, 0], [1.0, 0.3, 0.3], size=(800, 3))):
        p = p.astype(np.float32)
        loss = K.symmetry_loss(torch.as_tensor(p, device=device))
        expected = chamfer_brute_force(p.astype(np.float64))
        assert loss.item() == pytest.approx(expected, rel=1e-4)
        # a caller's box, here far larger than the cloud, sizes the search but not the result
        box = np.array([[-3.0, -2, -2], [3, 2, 2]])
        assert K.symmetry_loss(torch.as_tensor(p, device=device), bounds=box).item() == pytest.approx(expected, rel=1e-4)
        # nor does the surface area that sizes the cells (the tube's, 2 pi 0.3 x 0.6 m; for the cloud, cells of 5.6 cm)
        with_area = K.symmetry_loss(torch.as_tensor(p, device=device), bounds=box, grid=K.mirror_grid(device), area=1.13)
        assert with_area.item() == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("device", DEVICES)
def test_mirror_neighbours_are_the_kd_trees_nearest(device):
    """Every point's neighbour is the one scipy's KD-tree finds nearest its mirror image, for points
    inside the box, beyond it (border cells) and with one grid rebuilt for another point count."""
    from tailor_warp.kernels.symmetry import MAX_CELLS, nearest_mirror_neighbours

    rng = np.random.default_rng(3)
    grid = K.mirror_grid(device)
    box = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    for n, spread in ((2000, 0.9), (1200, 1.6)):  # the second cloud reaches past the box
        p = rng.uniform(-spread, spread, size=(n, 3)).astype(np.float32)
        found = nearest_mirror_neighbours(wp.array(p, dtype=wp.vec3, device=device), box, grid=grid, area=4.0).numpy()
        distance, expected = cKDTree(p.astype(np.float64)).query(p * [-1.0, 1.0, 1.0])
        own = np.linalg.norm(p[found] - p * [-1.0, 1.0, 1.0], axis=1)
        np.testing.assert_allclose(own, distance, rtol=0, atol=1e-6)  # as near as the KD-tree's (float32 ties aside)
        assert (found == expected).mean() > 0.999
    # a point far beyond the box: its mirror image's nearest is in the box, one slab inside the border
    far = np.concatenate([rng.uniform([-0.5, -1, -1], [0.5, 1, 1], size=(2000, 3)), [[-12.0, 0, 0], [0.99, 0.9, 0.9], [0.93, 0, 0]]])
    far = far.astype(np.float32)
    found = nearest_mirror_neighbours(wp.array(far, dtype=wp.vec3, device=device), box, grid=grid, area=4.0).numpy()
    assert found[2000] == 2002  # (0.93, 0, 0), 11.07 from (12, 0, 0); the corner point is 11.08
    # an area far too small asks for cells finer than the grid may hold: coarser cells, the same neighbours
    found = nearest_mirror_neighbours(wp.array(p, dtype=wp.vec3, device=device), box, grid=grid, area=1e-9).numpy()
    assert np.prod(grid.shape[1:]) <= MAX_CELLS
    np.testing.assert_allclose(np.linalg.norm(p[found] - p * [-1.0, 1.0, 1.0], axis=1), distance, rtol=0, atol=1e-6)


@pytest.mark.skipif("cuda:0" not in DEVICES, reason="needs CUDA")
def test_two_mirror_grids_rebuilt_in_one_cuda_graph_keep_their_own_points():
    """Warp's HashGrid copies its descriptor from one static host variable, so two rebuilt in one
    graph replay with the same one; each of these grids keeps its own."""
    from tailor_warp.kernels.symmetry import nearest_mirror_neighbours

    rng = np.random.default_rng(4)
    box = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    clouds = [torch.as_tensor(rng.uniform(-s, s, size=(n, 3)), dtype=torch.float32, device="cuda:0") for n, s in ((3000, 0.5), (1000, 0.9))]
    grids = [K.mirror_grid("cuda:0") for _ in clouds]
    outs = [torch.empty(len(c), dtype=torch.int32, device="cuda:0") for c in clouds]

    def search():
        with wp.ScopedStream(wp.stream_from_torch(torch.cuda.current_stream()), sync_enter=False):
            for cloud, grid, out in zip(clouds, grids, outs):
                nearest_mirror_neighbours(wp.from_torch(cloud, dtype=wp.vec3), box, grid=grid, out=wp.from_torch(out), area=3.0)

    side = torch.cuda.Stream()
    with torch.cuda.stream(side):
        search()  # allocates the grids' buffers outside the capture
    torch.cuda.synchronize()
    graph = torch.cuda.CUDAGraph()
    with torch.cuda.graph(graph):
        search()
    for cloud in clouds:
        cloud.copy_(cloud * 0.9 + 0.01)  # new points, the same buffers
    outs[0].fill_(-1), outs[1].fill_(-1)
    graph.replay()
    torch.cuda.synchronize()
    for cloud, out in zip(clouds, outs):
        p = cloud.cpu().numpy().astype(np.float64)
        distance, _ = cKDTree(p).query(p * [-1.0, 1.0, 1.0])
        found = out.cpu().numpy()
        assert found.min() >= 0
        np.testing.assert_allclose(np.linalg.norm(p[found] - p * [-1.0, 1.0, 1.0], axis=1), distance, rtol=0, atol=1e-5)


def test_symmetry_bounds_must_be_a_box():
    p = torch.zeros((4, 3))
    for bad in (np.zeros((3, 3)), np.array([[1.0, 0, 0], [0, 1, 1]]), np.array([[np.nan, 0, 0], [1, 1, 1]])):
        with pytest.raises(InvalidParameterError, match=r"finite \(2, 3\) box"):
            K.symmetry_loss(p, bounds=bad)


def test_symmetric_points_have_zero_symmetry_loss():
    p = np.random.default_rng(0).normal(size=(300, 3))
    p = np.concatenate([p, p * [-1, 1, 1]]).astype(np.float32)
    assert K.symmetry_loss(torch.as_tensor(p)).item() == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("seed", SEEDS)
def test_symmetry_gradient_matches_finite_differences(seed):
    p = torch.as_tensor(np.random.default_rng(seed).uniform(-1, 1, size=(30, 3)), dtype=torch.float32)
    assert_gradient_matches(K.symmetry_loss, p)


# -------------------------------------------------------------------------------- regularizers


def uniform_laplacian_reference(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    a = igl.adjacency_matrix(f).astype(np.float64)
    deg = np.asarray(a.sum(1)).ravel()
    return (sp.diags(1 / deg) @ a - sp.eye(len(v))) @ v


def normal_consistency_reference(v: np.ndarray, f: np.ndarray) -> float:
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    faces_of_edge: dict[tuple[int, int], list[int]] = {}
    for i, tri in enumerate(f):
        for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
            faces_of_edge.setdefault((min(a, b), max(a, b)), []).append(i)
    terms = [1 - n[fs[a]] @ n[fs[b]] for fs in faces_of_edge.values() for a in range(len(fs)) for b in range(a + 1, len(fs))]
    return float(np.mean(terms))


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("name", list(MESHES))
def test_regularizer_values_match_references(name, device):
    v, f = MESHES[name]()
    v = jittered(v, 4)
    topology = K.surface_topology(v, f, device)
    t = torch.as_tensor(v, device=device)
    cot = igl.cotmatrix(v, f) @ v
    assert K.laplacian_loss(t, topology, "cotangent").item() == pytest.approx((cot**2).sum(1).mean(), rel=1e-10)
    uniform = uniform_laplacian_reference(v, f)
    assert K.laplacian_loss(t, topology, "uniform").item() == pytest.approx((uniform**2).sum(1).mean(), rel=1e-10)
    assert K.normal_consistency_loss(t, topology).item() == pytest.approx(normal_consistency_reference(v, f), rel=1e-10)
    # an onset above most corners of these meshes, so that many terms are active
    onset = 50.0
    excess = np.maximum(1 / np.tan(igl.internal_angles(v, f)) - 1 / np.tan(np.radians(onset)), 0.0)
    assert (excess > 0).mean() > 0.2
    assert K.angle_barrier_loss(t, topology, onset).item() == pytest.approx((excess**2).sum(1).mean(), rel=1e-10)


def test_angle_barrier_is_zero_above_its_onset_and_scale_free():
    # triangle (0,0), (1,0), (1,h): corner 0 is 10 degrees, corner 1 is 90, corner 2 is 80
    h = np.tan(np.radians(10.0))
    v = np.array([[0.0, 0, 0], [1, 0, 0], [1, h, 0], [0, 0, 1], [1, 0, 1], [0.5, 0.8, 1]])
    f = np.array([[0, 1, 2], [3, 4, 5]])
    topology = K.surface_topology(v, f, "cpu")
    expected = (1 / np.tan(np.radians(10.0)) - 1 / np.tan(np.radians(18.0))) ** 2 / 2  # corner 0, mean of 2 faces
    assert K.angle_barrier_loss(torch.as_tensor(v), topology, 18.0).item() == pytest.approx(expected, rel=1e-12)
    assert K.angle_barrier_loss(torch.as_tensor(3.7 * v), topology, 18.0).item() == pytest.approx(expected, rel=1e-12)
    assert K.angle_barrier_loss(torch.as_tensor(v), topology, 9.0).item() == 0.0
    with pytest.raises(InvalidParameterError, match=r"\(0, 60\)"):
        K.angle_barrier_loss(torch.as_tensor(v), topology, 75.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_regularizer_gradients_match_finite_differences(seed):
    v, f = two_components()
    v = jittered(v, seed)
    topology = K.surface_topology(v, f, "cpu")
    x = torch.as_tensor(v).requires_grad_()
    for kind in K.LAPLACIAN_KINDS:
        assert torch.autograd.gradcheck(lambda y, kind=kind: K.laplacian_loss(y, topology, kind), (x,))
    assert torch.autograd.gradcheck(lambda y: K.normal_consistency_loss(y, topology), (x,))
    assert torch.autograd.gradcheck(lambda y: K.angle_barrier_loss(y, topology, 50.0), (x,))


def test_unknown_laplacian_kind_is_rejected():
    v, f = sphere(1)
    with pytest.raises(InvalidParameterError, match="uniform, cotangent"):
        K.laplacian_loss(torch.as_tensor(v), K.surface_topology(v, f, "cpu"), "harmonic")
