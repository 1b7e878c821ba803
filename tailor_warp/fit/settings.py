"""The fit's settings: Tailor's defaults (section 4.1) and the measurement guidance weight."""

from __future__ import annotations

from dataclasses import dataclass

# Measurement targets are squared normalized errors: with the garment's half-size near 0.5 m, a
# 1 cm miss is (0.02)^2 = 4e-4, so 1e5 makes it cost 40, like 1 % of the samples 8 mm deep under
# lambda_coll; the targets then hold to a few millimetres without overriding collisions.
MEASURE_WEIGHT = 1e5

# Surface samples per iteration when FitSettings.samples is None: the paper's 50 000 on CUDA, and
# 5 000 on the CPU, where Warp runs one thread: a tenth of the samples costs about a third of the
# time with every target met and the same min angle (`tailor bench fit`, figures in
# benchmarks/README.md): collision and blocking are sampled; L_sym, L_lap, L_nc and L_angle see
# every vertex whatever the sample count.
PAPER_SAMPLES = 50_000
CPU_SAMPLES = 5_000


@dataclass(frozen=True)
class FitSettings:
    """Loss weights, sampling and optimizer settings of :func:`tailor_warp.fit.fit_garment`.

    Distances (``eps``) are in the normalized frame where the garment spans [-1, 1]. The paper's
    values: lambda_coll 5e5, lambda_blk 1e5, lambda_lap = lambda_nc 2e4, lambda_sym 5e5 (when the
    geometry is symmetric), eps 0.005, 50 000 samples, Adam at lr 0.002 for 600 iterations.
    ``samples=None`` takes the paper's 50 000 on CUDA and ``CPU_SAMPLES`` on the CPU (see
    :meth:`samples_on`).
    ``symmetry`` says which points L_sym's Chamfer distance compares with their mirror images:
    the paper's surface samples (``"samples"``) or the mesh's own vertices (``"vertices"``, the
    default). Sample Chamfer never reaches zero: each sample's mirror image lands between random
    samples, a noise floor of the sample spacing (8 mm at 5 000 samples on a T-shirt) whose
    gradient, at lambda_sym = 5e5 the largest term, jitters vertices and wrecks triangles over
    600 iterations (figures in ``benchmarks/README.md``). Our templates are built
    mirror-symmetric, so their vertex set is its own mirror image and the vertex Chamfer is an
    exact, noise-free zero at symmetry; a garment whose ``mirror`` map has gaps (an imported,
    asymmetric mesh) falls back to the samples.
    ``free_translation`` adds one translation of the whole garment to the optimized variables:
    the Jacobians fix the shape only up to translation, and the Poisson solve pins it by keeping
    the centroid, so lengthening a skirt by 20 cm would otherwise lift its waist by about 10.
    ``lambda_angle`` weighs L_angle (:func:`tailor_warp.kernels.angle_barrier_loss`), which is zero while every
    fitted corner is at least ``angle_barrier_deg`` and grows as cot(angle) past it. It is not in
    the paper. Without it the fit squashes a few boundary-edge triangles at the armholes and
    shoulder straps, where L_coll pushes the open edge off the body while nothing resists shear
    (L_lap and L_nc see positions and normals, not angles), below the 15 degree acceptance
    limit (the measurement is in ``benchmarks/README.md``). Starting the barrier at 18 degrees
    leaves every other face (templates start at 20-28 degrees) untouched and stops squashed ones
    short of 15.
    ``lambda_guidance`` scales the guidance loss; None means 1 for ISM (Eq. 1 has no weight) and
    ``MEASURE_WEIGHT`` for measurement targets.
    ``cuda_graph`` replays the iterations from one captured CUDA graph on CUDA when every part of
    an iteration can be captured (:mod:`tailor_warp.fit.graph`); off, or on the CPU, every
    iteration launches its kernels one by one.
    """

    iterations: int = 600
    lr: float = 0.002
    samples: int | None = None
    eps: float = 0.005
    lambda_coll: float = 5e5
    lambda_blk: float = 1e5
    lambda_sym: float = 5e5
    lambda_lap: float = 2e4
    lambda_nc: float = 2e4
    lambda_angle: float = 1e6
    angle_barrier_deg: float = 18.0
    lambda_guidance: float | None = None
    laplacian: str = "uniform"
    symmetry: str = "vertices"
    free_translation: bool = True
    seed: int = 0
    device: str | None = None
    cuda_graph: bool = True

    def samples_on(self, device: str) -> int:
        """Surface samples per iteration on ``device``: ``samples``, or the device's default."""
        if self.samples is not None:
            return self.samples
        return CPU_SAMPLES if device == "cpu" else PAPER_SAMPLES
