"""Fabric presets in SI units, and how they map onto Newton's cloth parameters.

Each preset is a woven or knitted fabric a garment is commonly made of. The numbers are typical
values, not measurements of one bolt of cloth:

- ``density``: areal mass [kg/m^2], from the fabric weights the trade quotes (g/m^2, ounces per
  square yard for denim, momme for silk: 1 oz/yd^2 = 33.9 g/m^2, 1 momme = 4.34 g/m^2).
- ``stretch``: tensile stiffness along the warp at small strain [N/m] (Young's modulus times
  thickness). Order of magnitude from Kawabata (KES-FB1) tensile curves of apparel fabrics, whose
  initial slopes lie around 10^3 - 10^4 N/m for wovens and an order lower for knits.
- ``shear``: in-plane shear stiffness [N/m], from KES-FB1 shear rigidity G quoted in gf/(cm deg):
  1 gf/(cm deg) = 0.98 N/m per degree = 56 N/m per radian. Shirting cotton G ~ 1-2, denim ~ 3-6,
  silk ~ 0.3-0.6.
- ``bend``: bending rigidity [N m], from KES-FB2 bending rigidity B quoted in gf cm^2/cm:
  1 gf cm^2/cm = 9.8e-5 N m. Shirting cotton B ~ 0.1, denim ~ 2, silk ~ 0.03, leather ~ 20.
- ``damping``: a numerical damping coefficient [N s/m] for the membrane (Newton's ``tri_kd``,
  absolute units since Newton 1.4). Cloth's own internal friction is small; this only removes the
  high-frequency ringing an implicit solver leaves, and is kept well below the stiffness so the
  drape still falls at gravity's pace.
- ``friction``: Coulomb coefficient against skin, from textile-on-skin tribology measurements
  (forearm skin against fabrics: roughly 0.2 for smooth silk to 0.6 for napped or knitted cloth).
- ``thickness`` [m]: typical caliper of the fabric; it sets the collision radius of its particles.

Mapping onto Newton's Style3D solver (the default, ``newton.solvers.style3d.add_cloth_mesh``): its
anisotropic membrane takes ``tri_aniso_ke = (stretch, stretch, shear)`` [N/m] along the grain
(weft, warp) and in shear, so all three preset values enter directly; ``edge_aniso_ke`` takes the
bending rigidity ``bend`` [N m] (Style3D's bending uses the cotangent-weighted discrete shell,
already normalised by the mesh), ``tri_kd`` the damping and ``density`` the areal mass.

Mapping onto Newton's VBD (``ModelBuilder.add_cloth_mesh``): VBD's triangle is an isotropic stable
Neo-Hookean membrane whose ``tri_ke`` and ``tri_ka`` are the 2D Lamé parameters mu and lambda
[N/m]. An isotropic plane-stress sheet of Young's modulus ``stretch`` and Poisson ratio nu has
``mu = stretch / (2 (1 + nu))`` and ``lambda = stretch nu / (1 - nu^2)``; we take nu = 0.3. The
preset's ``shear`` cannot enter an isotropic membrane (cloth shears far more easily than it
stretches), so under VBD every fabric is stiffer in shear than in life; the value is kept for
solvers with an anisotropic membrane (Style3D's ``tri_aniso_ke = (stretch, stretch, shear)``).
Bending: Newton's dihedral energy per edge is ``0.5 edge_ke L (theta - theta0)^2`` with L the
rest edge length. A plate of rigidity B bent to curvature k stores ``0.5 B k^2`` per area; a
mesh with hinges a distance h apart bends by ``theta = k h`` per hinge, so the two agree when
``edge_ke = B / h``. We use the garment's mean edge length for h (see :func:`newton_cloth_params`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tailor_warp.errors import InvalidParameterError, check_range, unknown_name_error

POISSON_RATIO = 0.3


@dataclass(frozen=True)
class Fabric:
    """A cloth material in SI units (see the module docstring for where the numbers come from)."""

    name: str
    density: float  # kg/m^2
    stretch: float  # N/m
    shear: float  # N/m
    bend: float  # N m
    damping: float  # N s/m
    friction: float  # dimensionless, against skin
    thickness: float  # m

    def to_dict(self) -> dict[str, float | str]:
        return asdict(self)


FABRICS: dict[str, Fabric] = {
    # shirting/poplin, 120-150 g/m^2; KES B ~ 0.1 gf cm^2/cm, G ~ 1.5 gf/(cm deg)
    "cotton": Fabric("cotton", density=0.14, stretch=5.0e3, shear=85.0, bend=1.0e-5, damping=5.0, friction=0.45, thickness=0.3e-3),
    # 12-13 oz/yd^2 denim = 0.41-0.44 kg/m^2; KES B ~ 2 gf cm^2/cm, G ~ 4 gf/(cm deg)
    "denim": Fabric("denim", density=0.42, stretch=2.0e4, shear=225.0, bend=2.0e-4, damping=10.0, friction=0.5, thickness=0.8e-3),
    # 16-19 momme charmeuse = 0.07-0.08 kg/m^2; KES B ~ 0.03 gf cm^2/cm, G ~ 0.4 gf/(cm deg)
    "silk": Fabric("silk", density=0.075, stretch=2.0e3, shear=22.0, bend=3.0e-6, damping=2.0, friction=0.25, thickness=0.15e-3),
    # single-jersey cotton knit, 160-200 g/m^2; knits stretch an order more easily than wovens
    "knit": Fabric("knit", density=0.18, stretch=5.0e2, shear=30.0, bend=5.0e-6, damping=2.0, friction=0.6, thickness=0.6e-3),
    # 1 mm garment leather, ~0.85 g/cm^3 -> 0.85 kg/m^2; KES B ~ 20 gf cm^2/cm
    "leather": Fabric("leather", density=0.85, stretch=4.0e4, shear=1.0e3, bend=2.0e-3, damping=20.0, friction=0.5, thickness=1.2e-3),
    # sheer chiffon (silk or polyester), 30-50 g/m^2; drapes like silk, lighter still
    "chiffon": Fabric("chiffon", density=0.04, stretch=1.5e3, shear=15.0, bend=1.0e-6, damping=1.0, friction=0.25, thickness=0.1e-3),
    # polyester fleece, 200-300 g/m^2: a knit base under a lofty pile, thick and soft to bend
    "fleece": Fabric("fleece", density=0.25, stretch=8.0e2, shear=40.0, bend=3.0e-5, damping=3.0, friction=0.6, thickness=2.5e-3),
    # worsted suiting, 250-300 g/m^2; KES B ~ 0.15 gf cm^2/cm, G ~ 0.8 gf/(cm deg)
    "wool": Fabric("wool", density=0.27, stretch=8.0e3, shear=45.0, bend=1.5e-5, damping=5.0, friction=0.5, thickness=0.6e-3),
}
# the garment templates name the knit by its construction: single jersey is our "knit" preset
FABRICS["jersey"] = Fabric("jersey", **{k: v for k, v in FABRICS["knit"].to_dict().items() if k != "name"})


def fabric_named(name: str) -> Fabric:
    """The preset called ``name``; an error listing the presets when there is none."""
    try:
        return FABRICS[name]
    except KeyError:
        raise unknown_name_error("fabric", name, FABRICS) from None


def checked_fabric(fabric: Fabric) -> Fabric:
    """``fabric`` if every value is physical; an error naming the first that is not."""
    for field, low, high in (
        ("density", 1e-3, 10.0),
        ("stretch", 1.0, 1e13),
        ("shear", 0.0, 1e13),
        ("bend", 0.0, 1.0),
        ("damping", 0.0, 1e6),
        ("friction", 0.0, 2.0),
        ("thickness", 1e-5, 0.05),
    ):
        check_range("fabric", f"{fabric.name}.{field}", getattr(fabric, field), low, high)
    return fabric


def newton_cloth_params(fabric: Fabric, mean_edge_length: float) -> dict[str, float]:
    """Keyword arguments for ``add_cloth_mesh`` (density, tri_ke/ka/kd, edge_ke/kd) for ``fabric``.

    ``mean_edge_length`` [m] is the garment mesh's, the hinge spacing of its bending elements.
    """
    if not (np.isfinite(mean_edge_length) and mean_edge_length > 0):
        raise InvalidParameterError(f"mean edge length {mean_edge_length!r} must be a positive number of meters")
    nu = POISSON_RATIO
    return {
        "density": fabric.density,
        "tri_ke": fabric.stretch / (2.0 * (1.0 + nu)),
        "tri_ka": fabric.stretch * nu / (1.0 - nu * nu),
        "tri_kd": fabric.damping,
        "edge_ke": fabric.bend / mean_edge_length,
        # bending damping in proportion to the membrane's: bending modes ring too otherwise
        "edge_kd": fabric.damping * fabric.bend / max(fabric.stretch, 1e-12),
    }

