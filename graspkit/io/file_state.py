"""The state of a file as the per-process caches of what was read from it key it (issue #14): a
file edited, replaced or touched is read again."""

from __future__ import annotations

import os

__all__ = ["file_state"]


def file_state(path) -> tuple:
    """``(path, device, inode, size, mtime in ns)`` of a file, ``(path, None)`` if it cannot be
    stat'ed (nothing is cached for it then)."""
    try:
        st = os.stat(path)
    except (OSError, ValueError):
        return (str(path), None)
    return (str(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
