"""Physics data on the avatar's prims: the body as a collider, each garment's fabric in SI units.

A simulator reading the avatar finds here what the cloth drape used (``tailor_warp.sim``):

- Every layer states ``kilogramsPerUnit = 1`` beside ``metersPerUnit = 1``
  (:func:`tailor_warp.usd.stage.new_layer_stage`), so every number below is in SI units.
- The body Mesh is a collider: ``UsdPhysics.CollisionAPI`` and ``UsdPhysics.MeshCollisionAPI``
  with ``physics:approximation = none``, the triangle mesh itself, as the cloth collides with it
  (a convex hull would fill the armpits and the gap between the legs).
- Each garment Mesh carries its fabric preset (a ``tailor_warp.sim.fabrics.Fabric``, handed in by
  the caller: this module looks nothing up) as the documented
  ``tailor:physics:*`` attributes of :data:`FABRIC_ATTRIBUTES`, and ``UsdPhysics.MassAPI``'s
  ``physics:density``: UsdPhysics' density is per volume, so it is the areal density over the
  fabric's thickness, the volumetric density of a sheet of that caliper.
- A garment with a waistband names the band's faces, which the drape stiffens with interfacing
  (:mod:`tailor_warp.waistband`), as the ``UsdGeom.Subset`` ``waistband`` of family
  ``tailor:interfacing``, with the stretch stiffness they were given as its
  ``tailor:physics:stretchStiffness`` (the shear is scaled by the same factor over the fabric's).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pxr import Sdf, Usd, UsdGeom, UsdPhysics, Vt

# Fabric field -> (attribute name after "tailor:physics:", documentation stating the unit)
FABRIC_ATTRIBUTES: dict[str, tuple[str, str]] = {
    "density": ("arealDensity", "areal mass of the fabric [kg/m^2]"),
    "stretch": ("stretchStiffness", "tensile stiffness along the grain at small strain, Young's modulus times thickness [N/m]"),
    "shear": ("shearStiffness", "in-plane shear stiffness [N/m]"),
    "bend": ("bendStiffness", "bending rigidity [N m]"),
    "damping": ("damping", "membrane damping coefficient [N s/m]"),
    "friction": ("friction", "Coulomb friction coefficient against skin [1]"),
    "thickness": ("thickness", "caliper of the fabric, the collision radius of the cloth [m]"),
}
NAMESPACE = "tailor:physics"
INTERFACING_FAMILY = "tailor:interfacing"


def author_collider(prim: Usd.Prim) -> None:
    """Make the Mesh ``prim`` a collider of its own triangles (no approximating hull)."""
    UsdPhysics.CollisionAPI.Apply(prim)
    UsdPhysics.MeshCollisionAPI.Apply(prim).CreateApproximationAttr(UsdPhysics.Tokens.none)


def author_fabric(prim: Usd.Prim, fabric: Any) -> None:
    """Write the fabric preset's numbers (the fields of :data:`FABRIC_ATTRIBUTES`, SI units) on the garment Mesh ``prim``."""
    for field, (name, doc) in FABRIC_ATTRIBUTES.items():
        attribute = prim.CreateAttribute(f"{NAMESPACE}:{name}", Sdf.ValueTypeNames.Double, custom=True)
        attribute.Set(float(getattr(fabric, field)))
        attribute.SetDocumentation(doc)
    UsdPhysics.MassAPI.Apply(prim).CreateDensityAttr(fabric.density / fabric.thickness)


def author_interfacing(mesh: UsdGeom.Mesh, faces: np.ndarray, stretch: float) -> None:
    """The faces ``faces`` (F,) bool of ``mesh`` as its interfaced ``waistband`` subset, stiff as ``stretch`` [N/m]."""
    subset = UsdGeom.Subset.CreateGeomSubset(mesh, "waistband", UsdGeom.Tokens.face,
                                             Vt.IntArray.FromNumpy(np.flatnonzero(faces).astype(np.int32)),
                                             INTERFACING_FAMILY, UsdGeom.Tokens.nonOverlapping)
    name, doc = FABRIC_ATTRIBUTES["stretch"]
    attribute = subset.GetPrim().CreateAttribute(f"{NAMESPACE}:{name}", Sdf.ValueTypeNames.Double, custom=True)
    attribute.Set(float(stretch))
    attribute.SetDocumentation(doc + ", with the interfacing")


__all__ = ["FABRIC_ATTRIBUTES", "INTERFACING_FAMILY", "NAMESPACE", "author_collider", "author_fabric", "author_interfacing"]
