"""Input/output helpers (safe writes, limits, sanitising).
"""
