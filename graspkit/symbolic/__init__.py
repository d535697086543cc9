"""Symbolic GEROME-B (sympy): block algebra and printers (``blocks``), the elimination and the
canonical formulas (``gerome``), numeric evaluation of the formulas (``numeric``).
"""
