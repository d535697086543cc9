"""Numerics of the Fundamental Grasp Matrix (numpy/scipy only): the linearisation record
(``linearization``), the FGM (``fgm``), equilibration (``scaling``), rank decisions (``rank``),
Find-X / canonical form / GEROME-B (``solve``) and the closed forms (``closed_form``).
"""
