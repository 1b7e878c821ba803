"""The Poisson system's float32 factor (what the fit uses) against SciPy's SuperLU in float64."""

import numpy as np
import pytest
import scipy.sparse.linalg as spla
import torch

from tailor_warp import kernels as K
from tailor_warp.bench.njf import skirt


@pytest.mark.parametrize("factor_dtype", [torch.float32, torch.float64])
def test_factor_solves_the_reduced_laplacian(factor_dtype):
    v, f = skirt(10_000)
    system = K.poisson_system(v, f, "cpu", torch.float32, factor_dtype=factor_dtype)
    a = system.operators.reduced_laplacian()
    rng = np.random.default_rng(0)
    rhs = np.zeros((len(v), 3))
    rhs[system.operators.free] = a @ (v[system.operators.free] + rng.normal(scale=0.01, size=(a.shape[0], 3)))
    x = system.solve(torch.as_tensor(rhs)).numpy()
    expected = np.zeros_like(x)
    expected[system.operators.free] = spla.splu(a.tocsc()).solve(rhs[system.operators.free])
    error = np.abs(x - expected).max() / np.ptp(v, axis=0).max()
    # float32: a few float32 ulps times the Laplacian's condition; float64: round-off only
    assert error < (1e-4 if factor_dtype == torch.float32 else 1e-10)
    assert x.dtype == np.float64
