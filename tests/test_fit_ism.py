"""ISM on rectified flow: the gradient against a hand derivation on an analytic velocity field, the
normal renderer's gradient against finite differences, and ISM end to end on a tiny random SD3."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import trimesh

from tailor_warp.fit.ism import ISMGuidance, ISMSettings, ism_gradient, ism_surrogate_loss, sigma_of_timestep, timestep_range
from tailor_warp.fit.render import orbit_camera, render_normals, visible_faces


def _linear_field(seed: int, n: int = 4):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n, n)), rng.normal(size=n)
    return a, b, (lambda x, s: x @ torch.as_tensor(a).T + torch.as_tensor(b) * s)


@pytest.mark.parametrize("steps", [1, 2])
def test_ism_gradient_matches_hand_derivation_on_linear_field(steps):
    a, b, unconditional = _linear_field(0)
    c, d, guided = _linear_field(1)
    x0 = np.random.default_rng(2).normal(size=(3, 4))
    s, t = 0.3, 0.7
    # By hand: Euler from sigma 0 to s in `steps` equal steps of h, with v(x, sigma) = A x + b sigma.
    h, x, sigma = s / steps, x0.copy(), 0.0
    for _ in range(steps):
        x = x + h * (x @ a.T + b * sigma)
        sigma += h
    target = x @ a.T + b * s
    x_t = x + (t - s) * target
    expected = 0.5 * ((x_t @ c.T + d * t) - target)
    got = ism_gradient(torch.as_tensor(x0), s, t, unconditional, guided, inversion_steps=steps, weight=0.5)
    np.testing.assert_allclose(got.numpy(), expected, rtol=1e-12, atol=1e-12)


def test_ism_gradient_vanishes_when_the_guided_field_is_the_unconditional_one_on_a_straight_path():
    # v = eps - x0 exactly (a straight flow from x0 to a fixed eps): the trajectory is exact, so the
    # target and the prediction agree and ISM pushes nowhere.
    eps = torch.randn(2, 3, dtype=torch.float64)
    x0 = torch.randn(2, 3, dtype=torch.float64)
    field = lambda x, s: (eps - x) / (1 - s) if s < 1 else eps - x0
    # along x_sigma = (1-sigma) x0 + sigma eps, (eps - x)/(1 - sigma) = eps - x0
    got = ism_gradient(x0, 0.2, 0.6, field, field, inversion_steps=3)
    assert got.abs().max() < 1e-12


def test_surrogate_loss_gradient_is_the_ism_gradient():
    x0 = torch.randn(2, 4, dtype=torch.float64, requires_grad=True)
    g = torch.randn(2, 4, dtype=torch.float64)
    ism_surrogate_loss(x0, g).backward()
    assert torch.equal(x0.grad, g)


def test_bad_sigmas_raise():
    from tailor_warp.errors import InvalidParameterError
    f = lambda x, s: x
    with pytest.raises(InvalidParameterError, match="expected 0 <= s <= t <= 1"):
        ism_gradient(torch.zeros(1), 0.8, 0.5, f, f)


def test_timestep_schedule_and_shift():
    s = ISMSettings()
    assert timestep_range(299, 600, s) == (500, 980) and timestep_range(300, 600, s) == (50, 980)
    # shift 1 is the identity; shift 3 at u = 0.5 gives 1.5 / 2 = 0.75
    assert sigma_of_timestep(250, shift=1.0) == pytest.approx(0.25)
    assert sigma_of_timestep(500, shift=3.0) == pytest.approx(0.75)


def _sphere(subdivisions: int = 2) -> tuple[torch.Tensor, torch.Tensor]:
    m = trimesh.creation.icosphere(subdivisions)
    return torch.tensor(m.vertices * 0.8, dtype=torch.float64), torch.tensor(m.faces, dtype=torch.int64)


def test_normal_render_values_against_analytic_sphere():
    v, f = _sphere(4)
    image, mask = render_normals(v, f, orbit_camera(0.0, 0.0, 32))
    # An orthographic view of a sphere of radius 0.8 covers pi 0.8^2 / 2.2^2 of the image, and the
    # camera-space normal at pixel (x, y) is (x, y, sqrt(r^2 - x^2 - y^2)) / r.
    assert mask.float().mean().item() == pytest.approx(np.pi * 0.64 / 4.84, abs=0.02)
    s = ((np.arange(32) + 0.5) / 32 * 2 - 1) * 1.1
    x, y = np.meshgrid(s, -s)
    inside = x**2 + y**2 < 0.7**2
    expected = np.stack([x, y, np.sqrt(np.clip(0.64 - x**2 - y**2, 0, None))]) / 0.8
    assert np.abs(image.numpy()[:, inside] - expected[:, inside]).max() < 0.02
    assert (image.numpy()[:, ~mask.numpy()] == 1.0).all()


def test_normal_render_gradient_matches_finite_differences():
    v, f = _sphere(2)
    v = v + 0.05 * torch.randn_like(v, generator=torch.Generator().manual_seed(0))
    camera = orbit_camera(40.0, 20.0, 24)
    weights = torch.randn(3, 24, 24, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    loss = lambda p: (render_normals(p, f, camera)[0] * weights).sum()
    p = v.clone().requires_grad_(True)
    loss(p).backward()
    seen = np.unique(visible_faces(v.numpy(), f.numpy(), camera))
    vertices = np.unique(f.numpy()[seen[seen >= 0]])[:6]
    eps = 1e-6
    for i in vertices:
        for c in range(3):
            plus, minus = v.clone(), v.clone()
            plus[i, c] += eps
            minus[i, c] -= eps
            fd = (loss(plus) - loss(minus)).item() / (2 * eps)
            assert p.grad[i, c].item() == pytest.approx(fd, rel=1e-4, abs=1e-6)


# --- ISM end to end on a tiny, randomly initialised SD3 built here (no downloads) --------------------

def _tiny_sd3_directory(path):
    from tailor_warp.diffusers_import import import_diffusers

    diffusers = import_diffusers("this test")  # first: it makes transformers' own imports work from a checkout
    from transformers import CLIPTextConfig, CLIPTextModelWithProjection, CLIPTokenizer
    vocab = {"<|startoftext|>": 0, "!": 1, "<|endoftext|>": 2}
    for ch in "abcdefghijklmnopqrstuvwxyz":
        vocab[ch] = len(vocab)
        vocab[ch + "</w>"] = len(vocab)
    (path / "vocab.json").write_text(json.dumps(vocab))
    (path / "merges.txt").write_text("#version: 0.2\n")
    tokenizer = CLIPTokenizer(str(path / "vocab.json"), str(path / "merges.txt"), pad_token="!", model_max_length=77)
    torch.manual_seed(0)
    text = CLIPTextConfig(hidden_size=32, intermediate_size=37, num_attention_heads=4, num_hidden_layers=2,
                          vocab_size=len(vocab), projection_dim=32, hidden_act="gelu",
                          bos_token_id=0, eos_token_id=2, pad_token_id=1)
    pipeline = diffusers.StableDiffusion3Pipeline(
        transformer=diffusers.SD3Transformer2DModel(
            sample_size=16, patch_size=1, in_channels=4, num_layers=1, attention_head_dim=8, num_attention_heads=4,
            caption_projection_dim=32, joint_attention_dim=32, pooled_projection_dim=64, out_channels=4),
        scheduler=diffusers.FlowMatchEulerDiscreteScheduler(shift=3.0),
        vae=diffusers.AutoencoderKL(sample_size=16, block_out_channels=(4,), layers_per_block=1, latent_channels=4,
                                    norm_num_groups=1, use_quant_conv=False, use_post_quant_conv=False,
                                    shift_factor=0.0609, scaling_factor=1.5035),
        text_encoder=CLIPTextModelWithProjection(text), tokenizer=tokenizer,
        text_encoder_2=CLIPTextModelWithProjection(text), tokenizer_2=tokenizer,
        text_encoder_3=None, tokenizer_3=None)
    pipeline.save_pretrained(path / "model")
    return path / "model"


@pytest.fixture(scope="module")
def tiny_ism(tmp_path_factory):
    model = _tiny_sd3_directory(tmp_path_factory.mktemp("sd3"))
    settings = ISMSettings(resolution=16, views=2)
    return ISMGuidance.from_pretrained(model, "a loose red dress", settings=settings, seed=0)


def test_ism_guidance_gradient_reaches_vertices_and_is_finite(tiny_ism):
    v, f = _sphere(2)
    p = v.float().clone().requires_grad_(True)
    tiny_ism.loss(p, f, iteration=0, iterations=10).backward()
    assert torch.isfinite(p.grad).all() and p.grad.abs().sum() > 0


def test_missing_model_directory_raises(tmp_path):
    from tailor_warp.errors import InputFileError
    with pytest.raises(InputFileError, match="model_index.json"):
        ISMGuidance.from_pretrained(tmp_path, "a dress")


def test_ism_gradient_reaches_the_jacobians_and_the_fit_loop_runs(tiny_ism):
    from test_fit import skirt

    from tailor_warp.body import build_body
    from tailor_warp.fit import FitSettings, fit_garment, normalization
    from tailor_warp.kernels import jacobians_from_vertices, poisson_system, vertices_from_jacobians
    from tailor_warp.spec import GarmentSpec

    body = build_body()
    garment = skirt(body)
    center, scale = normalization(garment.vertices)
    normalized = (garment.vertices - center) / scale
    system = poisson_system(normalized, garment.faces)
    jac = jacobians_from_vertices(system, torch.as_tensor(normalized, dtype=torch.float32)).detach().requires_grad_(True)
    faces = torch.as_tensor(garment.faces, dtype=torch.int64)
    tiny_ism.loss(vertices_from_jacobians(system, jac), faces, iteration=0, iterations=3).backward()
    assert torch.isfinite(jac.grad).all() and jac.grad.abs().sum() > 0

    spec = GarmentSpec(category="lower", template="tube")
    fitted, report = fit_garment(garment, body, spec, guidance=tiny_ism, settings=FitSettings(iterations=3, samples=2000))
    assert report.guidance == "ISMGuidance" and report.iterations == 3
    assert np.isfinite(fitted.vertices).all() and not np.array_equal(fitted.vertices, garment.vertices)


def test_expected_inversion_steps_of_tailors_schedule():
    """By hand, with interval 80 and stride 200: t in [500, 980] gives t_s in [420, 900], 3 steps
    up to 600, 4 up to 800, 5 beyond (180, 200 and 100 of 480); t in [50, 980] adds 1 step on
    [50, 280] (t_s 0 counts as 1) and 2 on (280, 480]."""
    from tailor_warp.bench.ism import expected_inversion_steps

    s = ISMSettings()
    assert expected_inversion_steps(s.warmup_timesteps, s) == pytest.approx((180 * 3 + 200 * 4 + 100 * 5) / 480, abs=1e-3)
    assert expected_inversion_steps(s.timesteps, s) == pytest.approx((230 * 1 + 200 * 2 + 200 * 3 + 200 * 4 + 100 * 5) / 930, abs=1e-3)


def test_ism_bench_counts_the_transformer_calls_of_each_iteration():
    """tailor bench ism at toy widths on the CPU: one guided call (both halves, 2 x views) per
    iteration and k + 1 unconditional ones (k in 1..5 inversion steps, the target)."""
    import argparse

    from tailor_warp.bench.ism import measure

    row = measure(argparse.Namespace(device="cpu", models="tiny", template="skirt_aline", iterations=2, resolution=32))
    assert row["guided_calls"] == 2
    assert 2 * 2 <= row["unconditional_calls"] <= 6 * 2
    assert 0 < row["transformer_seconds_per_iteration"] < row["seconds_per_iteration"]
    assert row["projected_fit_seconds"] > 600 * row["guided_call_seconds"]
