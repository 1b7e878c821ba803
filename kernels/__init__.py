"""Differentiable Warp kernels: NJF Poisson deformation and the geometric losses (CPU and CUDA)."""
