"""Grasp analysis on the FGM (numerics only, no printing): properties (§4, ``properties``), task
subspaces (§5-6, ``subspaces``), the taxonomy of nullity patterns (§7, ``taxonomy``).
"""
