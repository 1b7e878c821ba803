"""A sheet's free fall on cuda:0 and on the CPU: the coarse correction against Newton's PCG at 10 and 300 iterations."""
import sys
from dataclasses import replace

sys.path.insert(0, sys.argv[1])
from test_coarse_solve import FAR_BODY, sheet

from tailor_warp.sim.drape import DrapeSettings, drape

s = replace(DrapeSettings(), frames=10, stop_when_settled=False, air_damping=0.0, gravity_ramp_frames=0, self_contact=False,
            min_full_gravity_frames=0, settle_frames=1, verify_frames=1)
for device in ("cuda:0", "cpu"):
    for label, change in (("coarse 10", {}), ("jacobi 10", {"coarse_correction": False}), ("jacobi 300", {"coarse_correction": False, "linear_iterations": 300})):
        y = drape(*FAR_BODY, [sheet(30, 0.01)], replace(s, **change), device=device, progress=False).positions[0][:, :, 1].mean(axis=1)
        print(f"{device} {label}: fell {(y[0] - y[-1]) * 1000:.2f} mm in 10 frames", flush=True)
