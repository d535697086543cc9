"""YAML grasp configurations: safe reading (``reader``), the pydantic schema (``schema``), matrix
files (``files``) and the grasp builder (``build``).
"""
