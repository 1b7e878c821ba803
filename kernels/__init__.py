"""Differentiable Warp kernels: NJF Poisson deformation and the geometric losses (CPU and CUDA).

Everything takes and returns torch tensors on the device the operator was built for; gradients
flow through ``torch.autograd``. Build the per-mesh objects once (a Poisson system per template,
a topology per template, a BVH per body) and call the functions every iteration::

    system = poisson_system(template_v, template_f, device="cpu")
    topology = surface_topology(template_v, template_f, device="cpu")
    body = body_mesh(body_v, body_f, device="cpu")
    jac = jacobians_from_vertices(system, torch.as_tensor(template_v, dtype=torch.float32)).requires_grad_()
    for it in range(600):
        v = vertices_from_jacobians(system, jac)
        points, _, _ = sample_surface(v, topology.faces, 50_000, seed=it)
        loss = 5e5 * collision_loss(points, body, eps=0.005) + 5e5 * symmetry_loss(points) + ...
"""

from tailor_warp.kernels.blocking import Cylinders, cylinders
from tailor_warp.kernels.collision import BodyMesh, body_mesh, closest_points, signed_distance
from tailor_warp.kernels.njf import NJFOperators, PoissonSystem, njf_operators, poisson_system
from tailor_warp.kernels.regularizers import LAPLACIAN_KINDS, SurfaceTopology, surface_topology
from tailor_warp.kernels.symmetry import mirror_grid
from tailor_warp.kernels.torch_bridge import (
    angle_barrier_loss,
    blocking_loss,
    collision_loss,
    jacobians_from_vertices,
    laplacian_loss,
    normal_consistency_loss,
    sample_surface,
    symmetry_loss,
    vertices_from_jacobians,
)

__all__ = [
    "LAPLACIAN_KINDS",
    "BodyMesh",
    "Cylinders",
    "NJFOperators",
    "PoissonSystem",
    "SurfaceTopology",
    "angle_barrier_loss",
    "blocking_loss",
    "body_mesh",
    "closest_points",
    "collision_loss",
    "cylinders",
    "jacobians_from_vertices",
    "laplacian_loss",
    "mirror_grid",
    "njf_operators",
    "normal_consistency_loss",
    "poisson_system",
    "sample_surface",
    "signed_distance",
    "surface_topology",
    "symmetry_loss",
    "vertices_from_jacobians",
]
