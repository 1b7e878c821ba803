"""The offline fabric generator: prints and weaves evaluated in pattern coordinates.

Every map is a function of a texel's pattern coordinates ``q = (u, v)`` in meters (u across the
grain, v along it; :mod:`tailor_warp.texture.pattern_space`), so stripes follow each panel's grain,
a print has its true size on every panel, and it continues across the seams that pattern space
matches. With ``symmetric`` the print is evaluated at ``(|u|, v)``: mirror symmetric about each
chart's centre line, which for a panel cut on the fold is the garment's midline.

Colour bands (stripes, pinstripes, gingham, tartan) are box-filtered over the texel exactly (the
integral of the band function), dots are coverage-filtered, so nothing aliases at 10 px/cm.
Colours mix in linear light; the albedo is returned as sRGB. Weave-scale relief (plain weave,
3/1 twill, jersey, rib, leather grain) goes into a height field from which the tangent-space
normal map is taken (u: tangent, v: bitangent, +Z out of the cloth), and into the roughness.
A relief finer than ``_MIN_RELIEF_TEXELS`` texels is drawn at that period instead, so the
normal map shows the weave's direction without aliasing.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from tailor_warp.errors import InvalidParameterError, unknown_name_error
from tailor_warp.spec import TEXTURE_KINDS

MATERIAL_ROUGHNESS = {"cotton": 0.85, "denim": 0.9, "silk": 0.35, "knit": 0.9, "leather": 0.5, "wool": 0.95}
# Tartan thread colours by their customary letters (sRGB).
SETT_COLORS: dict[str, tuple[float, float, float]] = {
    "K": (0.06, 0.06, 0.07), "W": (0.94, 0.93, 0.9), "R": (0.72, 0.07, 0.09), "B": (0.1, 0.16, 0.42),
    "G": (0.05, 0.3, 0.16), "Y": (0.93, 0.76, 0.12), "N": (0.45, 0.45, 0.46), "A": (0.45, 0.62, 0.82),
    "P": (0.36, 0.16, 0.42), "O": (0.9, 0.42, 0.08), "T": (0.5, 0.33, 0.18), "M": (0.55, 0.07, 0.12),
}
INDIGO = (0.12, 0.22, 0.42)
_MIN_RELIEF_TEXELS = 3.0
_RELIEF_M = 0.0003  # height of a weave bump (m): what the normal map's slopes come from
_TABLE_STEPS_PER_TEXEL = 64


@dataclass
class FabricDesign:
    """What the generator draws. Lengths in centimetres; colours sRGB in [0, 1], the main one first.

    ``direction`` is where stripes run: ``along`` the grain (vertical on a shirt) or ``across``.
    ``sett`` is a tartan thread count such as ``"K4 R24 K24 Y4"`` (colour letters of
    :data:`SETT_COLORS`, or ``C0:``, ``C1:``... for ``colors``, as in ``"K4 C0:24"``), mirrored at
    its ends as tartans are.
    """

    kind: str = "solid"
    colors: list[tuple[float, float, float]] = field(default_factory=list)
    material: str = "cotton"
    direction: str = "across"
    stripe_cm: float = 1.0
    period_cm: float = 2.0
    sett: str = "K4 R24 K24 Y4"
    thread_mm: float = 0.9
    dot_cm: float = 1.0
    dot_spacing_cm: float = 3.0
    motif_cm: float = 6.0
    symmetric: bool = True
    seed: int = 0

    def __post_init__(self) -> None:
        if self.kind not in TEXTURE_KINDS:
            raise unknown_name_error("texture pattern", self.kind, TEXTURE_KINDS)
        if self.material not in MATERIAL_ROUGHNESS:
            raise unknown_name_error("texture material", self.material, MATERIAL_ROUGHNESS)
        if self.direction not in ("along", "across"):
            raise InvalidParameterError(f"stripe direction {self.direction!r} is invalid: expected 'along' or 'across'")
        for name in ("stripe_cm", "period_cm", "thread_mm", "dot_cm", "dot_spacing_cm", "motif_cm"):
            if not float(getattr(self, name)) > 0.0:
                raise InvalidParameterError(f"texture {name}={getattr(self, name)!r} is invalid: expected a positive length")
        if self.stripe_cm >= self.period_cm:
            raise InvalidParameterError(f"stripe_cm={self.stripe_cm} is not below period_cm={self.period_cm}: "
                                        "expected a stripe narrower than its repeat")
        self.colors = [tuple(float(c) for c in color) for color in self.colors]
        for color in self.colors:
            if len(color) != 3 or not all(0.0 <= c <= 1.0 for c in color):
                raise InvalidParameterError(f"texture colour {color!r} is invalid: expected three numbers in [0, 1]")
        parse_sett(self.sett, self.colors)


@dataclass
class Fabric:
    """Maps of one garment over a pattern-space grid: sRGB albedo, raw normal (0.5 + n / 2), roughness."""

    albedo: np.ndarray  # (S, S, 3) float32 sRGB in [0, 1]
    normal: np.ndarray  # (S, S, 3) float32 tangent-space normal encoded in [0, 1]
    roughness: np.ndarray  # (S, S) float32


def parse_sett(sett: str, colors: list[tuple[float, float, float]] = ()) -> list[tuple[tuple[float, float, float], int]]:
    """A tartan sett as (sRGB colour, thread count) stripes, mirrored: ``K4 R24 K24 Y4`` -> K4 R24 K24 Y4 K24 R24."""
    stripes = []
    for token in sett.split():
        match = re.fullmatch(r"(C\d+:|[A-Z])(\d+)", token.strip().upper())
        if match is None or int(match.group(2)) < 1:
            raise InvalidParameterError(f"sett token {token!r} in {sett!r} is invalid: expected a colour letter "
                                        f"({''.join(SETT_COLORS)}, or C0:, C1:... for the given colours) and a thread count")
        name = match.group(1)
        if name.endswith(":"):
            index = int(name[1:-1])
            if index >= len(colors):
                raise InvalidParameterError(f"sett token {token!r} names colour {index} of {len(colors)} given colours")
            color = colors[index]
        elif name in SETT_COLORS:
            color = SETT_COLORS[name]
        else:
            raise InvalidParameterError(f"sett colour {name!r} in {sett!r} is unknown: expected one of {', '.join(SETT_COLORS)}")
        stripes.append((tuple(color), int(match.group(2))))
    if not stripes:
        raise InvalidParameterError("sett is empty: expected thread counts such as 'K4 R24 K24 Y4'")
    return stripes + stripes[-2:0:-1]


def generate(q: np.ndarray, design: FabricDesign, texel: float) -> Fabric:
    """The maps at pattern coordinates ``q`` ((S, S, 2) meters; ``texel`` the grid step in meters)."""
    shape = q.shape[:2]
    u = q[..., 0].reshape(-1).astype(np.float32)
    v = q[..., 1].reshape(-1).astype(np.float32)
    if design.symmetric:
        u = np.abs(u)
    linear, height, rough = _DRAW[design.kind](u, v, design, texel)
    if design.kind not in _OWN_RELIEF:
        height = height + _weave(u, v, design.material, texel)
    albedo = srgb_from_linear(linear).reshape(*shape, 3).astype(np.float32)
    roughness = np.clip(MATERIAL_ROUGHNESS[design.material] + rough, 0.05, 1.0).reshape(shape).astype(np.float32)
    return Fabric(albedo, normal_map(height.reshape(shape) * _RELIEF_M, texel), roughness)


def normal_map(height: np.ndarray, texel: float) -> np.ndarray:
    """(S, S, 3) tangent-space normals encoded in [0, 1] of a height field (m) on a grid of step ``texel`` (m).

    Image columns run along +u (the tangent), rows down, i.e. along -v (the bitangent is +v).
    """
    d_row, d_col = np.gradient(height.astype(np.float32), texel)
    half = 0.5 / np.sqrt(d_row * d_row + d_col * d_col + 1.0)  # half the inverse length of (-d_col, d_row, 1)
    return np.stack([0.5 - d_col * half, 0.5 + d_row * half, 0.5 + half], axis=-1).astype(np.float32)  # dh/dv = -dh/drow


def linear_from_srgb(srgb) -> np.ndarray:
    srgb = np.asarray(srgb, dtype=np.float64)
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def srgb_from_linear(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(np.asarray(linear, dtype=np.float32), 0.0, 1.0)
    return np.where(linear <= 0.0031308, linear * np.float32(12.92), np.float32(1.055) * linear ** np.float32(1.0 / 2.4)
                    - np.float32(0.055))


# --- band functions: exact box filters of periodic colour sequences --------------------------------


def bands(x: np.ndarray, widths, colors: np.ndarray, texel: float) -> np.ndarray:
    """(N, 3) linear colour of the periodic bands (``widths`` m, ``colors`` linear) box-filtered over ``texel``.

    Band 0 is centred on x = 0, so a sequence that is symmetric about its first band gives a
    colour symmetric in x. The filtered colour is tabulated over one period, finely enough
    (:data:`_TABLE_STEPS_PER_TEXEL` entries per texel) that a linear lookup is off by at most
    1/256 (one 8-bit step), at the kinks of the filtered function.
    """
    widths = np.asarray(widths, dtype=np.float64)
    colors = np.asarray(colors, dtype=np.float64)
    edges = np.concatenate([[0.0], np.cumsum(widths)])
    period = float(edges[-1])
    prefix = np.concatenate([np.zeros((1, 3)), np.cumsum(widths[:, None] * colors, axis=0)])

    def integral(position: np.ndarray) -> np.ndarray:
        turns = np.floor(position / period)
        rest = position - turns * period
        band = np.clip(np.searchsorted(edges, rest, side="right") - 1, 0, len(widths) - 1)
        return turns[:, None] * prefix[-1] + prefix[band] + (rest - edges[band])[:, None] * colors[band]

    half = 0.5 * max(texel, 1e-9)
    steps = int(min(max(np.ceil(period / (2.0 * half) * _TABLE_STEPS_PER_TEXEL), 64), 1 << 22))
    grid = np.arange(steps + 1) * (period / steps) + 0.5 * widths[0]
    table = ((integral(grid + half) - integral(grid - half)) / (2.0 * half)).astype(np.float32)
    position = np.mod(x, period) * (steps / period)
    index = np.minimum(position.astype(np.int64), steps - 1)
    frac = (position - index).astype(np.float32)[:, None]
    return table[index] * (1.0 - frac) + table[index + 1] * frac


def _pair(design: FabricDesign, second_default) -> tuple[np.ndarray, np.ndarray]:
    main = design.colors[0] if design.colors else (0.12, 0.2, 0.42)
    if len(design.colors) > 1:
        second = design.colors[1]
    else:
        second = second_default(main)
    return linear_from_srgb(main), linear_from_srgb(second)


def _luminance(linear) -> float:
    return float(np.dot(linear, (0.2126, 0.7152, 0.0722)))


def _contrast(main) -> tuple[float, float, float]:
    """White on a dark colour, a deep navy on a light one."""
    return (0.95, 0.94, 0.9) if _luminance(linear_from_srgb(main)) < 0.35 else (0.1, 0.14, 0.3)


def _solid(u, v, design, texel):
    main = linear_from_srgb(design.colors[0] if design.colors else (0.62, 0.64, 0.68))
    mottle = 1.0 + 0.04 * (fractal_noise(u, v, 0.05, 3, design.seed) - 0.5)
    return main * mottle[:, None], np.zeros_like(u), np.zeros_like(u)


def _stripes(u, v, design, texel):
    main, second = _pair(design, _contrast)
    x = u if design.direction == "along" else v
    stripe, period = design.stripe_cm / 100.0, design.period_cm / 100.0
    # band 0 (centred on the axis) is the stripe, then the ground
    color = bands(x, [stripe, period - stripe], np.stack([second, main]), texel)
    return color, np.zeros_like(u), np.zeros_like(u)


def _pinstripe(u, v, design, texel):
    main, second = _pair(design, lambda c: (0.82, 0.82, 0.8))
    line, period = design.stripe_cm / 100.0, design.period_cm / 100.0
    x = u if design.direction == "along" else v
    return bands(x, [line, period - line], np.stack([second, main]), texel), np.zeros_like(u), np.zeros_like(u)


def _plaid(u, v, design, texel):
    stripes = parse_sett(design.sett, design.colors)
    widths = np.array([count for _, count in stripes]) * design.thread_mm / 1000.0
    colors = linear_from_srgb(np.array([color for color, _ in stripes]))
    # Warp and weft carry the same sett; a 2/2 twill shows each half the time.
    color = 0.5 * (bands(u, widths, colors, texel) + bands(v, widths, colors, texel))
    pitch = max(2.0 * design.thread_mm / 1000.0, _MIN_RELIEF_TEXELS * texel)
    height = 0.5 * np.cos(2.0 * np.pi * (u + v) / pitch)
    return color, height, np.zeros_like(u)


def _gingham(u, v, design, texel):
    main, second = _pair(design, lambda c: (0.96, 0.96, 0.94))
    square = design.stripe_cm / 100.0
    widths, colors = [square, square], np.stack([main, second])
    return 0.5 * (bands(u, widths, colors, texel) + bands(v, widths, colors, texel)), np.zeros_like(u), np.zeros_like(u)


def _polka(u, v, design, texel):
    main, second = _pair(design, _contrast)
    spacing, radius = design.dot_spacing_cm / 100.0, 0.5 * design.dot_cm / 100.0
    # two square lattices, the second shifted by half a step both ways: a staggered (diagonal) grid
    distance = np.full(u.shape, np.inf)
    for shift in (0.0, 0.5 * spacing):
        du = np.abs((u - shift + 0.5 * spacing) % spacing - 0.5 * spacing)
        dv = np.abs((v - shift + 0.5 * spacing) % spacing - 0.5 * spacing)
        distance = np.minimum(distance, np.hypot(du, dv))
    cover = np.clip((radius - distance) / max(texel, 1e-9) + 0.5, 0.0, 1.0)
    return main * (1.0 - cover)[:, None] + second * cover[:, None], np.zeros_like(u), np.zeros_like(u)


def _denim(u, v, design, texel):
    # The warp is dyed deep: a bright colour word ("blue jeans") is taken down to indigo's lightness.
    warp = linear_from_srgb(design.colors[0] if design.colors else INDIGO)
    warp = warp * min(1.0, _luminance(linear_from_srgb(INDIGO)) / max(_luminance(warp), 1e-6))
    weft = linear_from_srgb((0.88, 0.87, 0.82))
    pitch = max(0.0015, _MIN_RELIEF_TEXELS * texel)
    # 3/1 right-hand twill: wales rising to the right at about 63 degrees to the weft
    wale = 0.5 + 0.5 * np.cos(2.0 * np.pi * (v - 2.0 * u) / (pitch * np.sqrt(5.0)))
    slub = fractal_noise(u * 12.0, v * 0.6, 0.02, 3, design.seed)  # streaks along the warp
    fade = fractal_noise(u, v, 0.12, 3, design.seed + 1)  # wear: large soft light patches
    weft_share = np.clip(0.06 + 0.05 * wale + 0.12 * (slub - 0.5) + 0.3 * np.clip(fade - 0.5, 0.0, None), 0.0, 1.0)
    color = warp * (1.0 - weft_share)[:, None] + weft * weft_share[:, None]
    return color, wale, 0.05 * (fade - 0.5)


def _jersey(u, v, design, texel):
    main = linear_from_srgb(design.colors[0] if design.colors else (0.55, 0.56, 0.6))
    wale = max(0.0012, _MIN_RELIEF_TEXELS * texel)
    course = max(0.0009, _MIN_RELIEF_TEXELS * texel)
    # knit stitches: columns of V loops along the grain, rows (courses) across it
    phase = (u / wale) % 1.0
    loop = np.cos(2.0 * np.pi * (v / course + np.abs(phase - 0.5)))
    height = 0.6 * np.cos(np.pi * (2.0 * phase - 1.0)) ** 2 + 0.4 * loop
    return main * (0.94 + 0.06 * height)[:, None], height, np.zeros_like(u)


def _ribbing(u, v, design, texel):
    main = linear_from_srgb(design.colors[0] if design.colors else (0.55, 0.56, 0.6))
    rib = max(0.002, _MIN_RELIEF_TEXELS * texel)
    height = 1.5 * np.cos(np.pi * u / rib) ** 2  # one rib up and one down per 2 rib widths
    return main * (0.85 + 0.15 * height / 1.5)[:, None], height, np.zeros_like(u)


def _herringbone(u, v, design, texel):
    main, second = _pair(design, lambda c: tuple(float(x) for x in np.clip(np.asarray(c) * 0.55 + 0.35, 0, 1)))
    band = design.stripe_cm / 100.0
    pitch = max(0.0015, _MIN_RELIEF_TEXELS * texel)
    column = np.floor(u / band)
    sign = np.where(column % 2 == 0, 1.0, -1.0)
    local = u - (column + 0.5) * band  # the twill turns at each band's edge, a V across the band pair
    wale = 0.5 + 0.5 * np.cos(2.0 * np.pi * (v + sign * np.abs(local)) / pitch)
    share = 0.35 + 0.3 * wale
    return main * (1.0 - share)[:, None] + second * share[:, None], wale, np.zeros_like(u)


def _floral(u, v, design, texel):
    ground = linear_from_srgb(design.colors[0] if design.colors else (0.93, 0.9, 0.82))
    palette = linear_from_srgb(np.array(design.colors[1:] or [(0.8, 0.2, 0.3), (0.95, 0.6, 0.2), (0.55, 0.35, 0.7)]))
    leaf, heart = linear_from_srgb((0.25, 0.45, 0.22)), linear_from_srgb((0.96, 0.8, 0.25))
    cell = design.motif_cm / 100.0
    color = np.broadcast_to(ground, (len(u), 3)).copy()
    # A motif stays within 0.35 cells of its centre, which lies 0.2..0.8 into its cell, so a texel
    # sees only its own cell and the neighbours on its nearer side.
    x, y = u / cell, v / cell
    ci, cj = np.floor(x), np.floor(y)
    step_i, step_j = np.where(x - ci < 0.5, -1.0, 1.0), np.where(y - cj < 0.5, -1.0, 1.0)
    for di in (0.0, 1.0):
        for dj in (0.0, 1.0):
            i, j = ci + di * step_i, cj + dj * step_j
            cells = _Cells(i, j, 0, 0)
            h = [cells.at(design.seed * 7 + k, 0, 0) for k in range(5)]
            cx, cy = (i + 0.2 + 0.6 * h[0]) * cell, (j + 0.2 + 0.6 * h[1]) * cell
            size = cell * (0.2 + 0.08 * h[3])
            dx, dy = u - cx, v - cy
            r = np.hypot(dx, dy)
            near = np.flatnonzero(r < 1.25 * size + texel)  # only these texels can touch this motif
            r, size = r[near], size[near]
            angle = np.arctan2(dy[near], dx[near]) + 2.0 * np.pi * h[2][near]
            here = color[near]
            # two leaves behind the flower, then five petals, then the heart
            leaf_r = size * 1.25 * np.abs(np.cos(angle - np.pi / 5.0)) ** 3
            cover = np.clip((leaf_r - r) / texel + 0.5, 0.0, 1.0) * (r > 0.5 * size)
            here += cover[:, None] * (leaf - here)
            petal = size * (0.55 + 0.45 * np.abs(np.cos(2.5 * angle)))
            cover = np.clip((petal - r) / texel + 0.5, 0.0, 1.0)
            tint = palette[np.floor(h[4][near] * len(palette)).astype(int) % len(palette)]
            here += cover[:, None] * (tint - here)
            cover = np.clip((0.22 * size - r) / texel + 0.5, 0.0, 1.0)
            here += cover[:, None] * (heart - here)
            color[near] = here
    return color, np.zeros_like(u), np.zeros_like(u)


def _camouflage(u, v, design, texel):
    colors = design.colors or [(0.33, 0.36, 0.22), (0.45, 0.38, 0.25), (0.16, 0.22, 0.13), (0.08, 0.08, 0.07)]
    palette = linear_from_srgb(np.array(colors))
    noise = fractal_noise(u, v, design.motif_cm / 100.0, 4, design.seed)
    second = fractal_noise(u, v, 0.6 * design.motif_cm / 100.0, 3, design.seed + 11)
    level = np.clip(((0.6 * noise + 0.4 * second) - 0.3) / 0.4 * len(palette), 0, len(palette) - 1).astype(int)
    return palette[level], np.zeros_like(u), np.zeros_like(u)


def _leather(u, v, design, texel):
    main = linear_from_srgb(design.colors[0] if design.colors else (0.3, 0.17, 0.09))
    grain = max(0.0012, _MIN_RELIEF_TEXELS * texel)
    cells = worley(u, v, grain, design.seed)
    mottle = fractal_noise(u, v, 0.04, 3, design.seed + 3)
    height = np.clip(cells / (0.5 * grain), 0.0, 1.0)
    return main * (0.85 + 0.25 * mottle)[:, None] * (0.9 + 0.1 * height)[:, None], height, 0.15 * (0.5 - height)


_DRAW = {
    "solid": _solid, "stripes": _stripes, "pinstripe": _pinstripe, "gingham": _gingham, "plaid": _plaid,
    "polka-dot": _polka, "denim": _denim, "jersey": _jersey, "ribbing": _ribbing, "herringbone": _herringbone,
    "floral": _floral, "camouflage": _camouflage, "leather": _leather,
}
_OWN_RELIEF = {"plaid", "denim", "jersey", "ribbing", "herringbone", "leather"}  # their relief replaces the weave


def _weave(u, v, material: str, texel: float) -> np.ndarray:
    """The material's weave relief where the pattern has none of its own: plain weave, twill, knit."""
    if material == "leather":
        return worley(u, v, max(0.0012, _MIN_RELIEF_TEXELS * texel), 5)
    pitch = max(0.0006, _MIN_RELIEF_TEXELS * texel)
    if material == "denim":
        return 0.5 + 0.5 * np.cos(2.0 * np.pi * (v - 2.0 * u) / (pitch * np.sqrt(5.0)))
    amplitude = 0.3 if material == "silk" else 1.0
    return amplitude * 0.5 * np.cos(2.0 * np.pi * u / pitch) * np.cos(2.0 * np.pi * v / pitch)


# --- noise ---------------------------------------------------------------------------------------


def _hash(i: np.ndarray, j: np.ndarray, seed: int) -> np.ndarray:
    """Uniform [0, 1) values of integer lattice points (a 32-bit integer mix), the same for the same seed."""
    x = (np.asarray(i, dtype=np.int64) * 73856093) ^ (np.asarray(j, dtype=np.int64) * 19349663) ^ (int(seed) * 83492791)
    x = (x ^ (x >> 13)) & 0xFFFFFFFF
    x = (x * 0x5BD1E995) & 0xFFFFFFFF
    x ^= x >> 15
    return (x & 0xFFFFFF) / float(0x1000000)


def value_noise(u: np.ndarray, v: np.ndarray, scale: float, seed: int) -> np.ndarray:
    """Smooth [0, 1] noise with features about ``scale`` meters across (hashed lattice, smoothstep blend)."""
    x, y = u / scale, v / scale
    i, j = np.floor(x), np.floor(y)
    fx, fy = x - i, y - j
    sx, sy = fx * fx * (3 - 2 * fx), fy * fy * (3 - 2 * fy)
    cells = _Cells(i, j, 0, 1)
    a, b = cells.at(seed, 0, 0), cells.at(seed, 1, 0)
    c, d = cells.at(seed, 0, 1), cells.at(seed, 1, 1)
    return (a + (b - a) * sx) * (1 - sy) + (c + (d - c) * sx) * sy


def fractal_noise(u: np.ndarray, v: np.ndarray, scale: float, octaves: int, seed: int) -> np.ndarray:
    """Value noise summed over octaves (each half the size and weight of the last), in [0, 1]."""
    total, weight, norm = np.zeros_like(u), 1.0, 0.0
    for octave in range(octaves):
        total += weight * value_noise(u, v, scale / 2**octave, seed + 101 * octave)
        norm += weight
        weight *= 0.5
    return total / norm


def worley(u: np.ndarray, v: np.ndarray, scale: float, seed: int) -> np.ndarray:
    """Distance (m) to the nearest of one jittered point per ``scale``-sized cell: leather's cells."""
    x, y = u / scale, v / scale
    i, j = np.floor(x), np.floor(y)
    fx, fy = x - i, y - j  # where each point lies in its own cell
    cells = _Cells(i, j, -1, 1)
    best = np.full(u.shape, np.inf, dtype=fx.dtype)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            dx = (di + cells.at(seed, di, dj)) - fx
            dy = (dj + cells.at(seed + 1, di, dj)) - fy
            best = np.minimum(best, dx * dx + dy * dy)
    return np.sqrt(best) * scale


class _Cells:
    """The lattice cells (i + di, j + dj), ``low <= di, dj <= high``, around many points, whose hashes
    (:func:`_hash`) are looked up from one table per seed over the cells' range: one gather per
    neighbour instead of hashing every point again. Points spread far wider than they are many
    (more cells than four per point) are hashed one by one instead."""

    def __init__(self, i: np.ndarray, j: np.ndarray, low: int, high: int):
        self.i, self.j = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
        self.i0, self.j0 = int(self.i.min()) + low, int(self.j.min()) + low
        self.rows, self.cols = int(self.i.max()) + high - self.i0 + 1, int(self.j.max()) + high - self.j0 + 1
        self.tabulated = self.rows * self.cols <= max(4 * self.i.size, 4096)
        if self.tabulated:
            self.base = (self.i - self.i0) * self.cols + (self.j - self.j0)
        self.tables: dict[int, np.ndarray] = {}

    def at(self, seed: int, di: int, dj: int) -> np.ndarray:
        """(N,) float32 hashes of the cells (i + di, j + dj) in [0, 1)."""
        if not self.tabulated:
            return _hash(self.i + di, self.j + dj, seed).astype(np.float32)
        if seed not in self.tables:
            rows = np.arange(self.i0, self.i0 + self.rows)[:, None]
            cols = np.arange(self.j0, self.j0 + self.cols)[None, :]
            self.tables[seed] = _hash(rows, cols, seed).astype(np.float32).ravel()
        return self.tables[seed][self.base + (di * self.cols + dj)]
