"""Batch evaluation of candidate synergy matrices (``graspkit batch``): vectorised fast path (``fast``),
reference path (``reference``), candidate files (``candidates``), ``--require`` expressions
(``require``) and the thread/Dask engine with its table writer (``engine``).
"""
