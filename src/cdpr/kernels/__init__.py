"""Compiled numerical cores (numba, cached on disk): arrays in, arrays and status codes out.

Kernels never print, raise inside loops, plot or touch files; the orchestration in
``cdpr.simulate`` turns their status codes into exceptions with context.
"""
