"""Benchmarks run as ``tailor bench NAME``: each prints figures and ratios, never asserts timing."""
