"""Bounded memos of structure-only results (index arrays, identity blocks, design operators).

What depends on a grasp's structure (numbers of contacts, joints and synergies, the model and its
inputs) and not on its numbers is computed once and kept in a module-level dict; the arrays kept are
read-only, so sharing them between analyses cannot leak a change. A memo is emptied when it reaches
:data:`MEMO_LIMIT` entries, which bounds its memory in a long sweep over many structures.
"""

from __future__ import annotations

from typing import Any

#: Entries a memo may hold before it is emptied.
MEMO_LIMIT: int = 256


def remember(memo: dict, key: Any, value: Any) -> Any:
    """``memo[key] = value`` (after emptying ``memo`` if it holds :data:`MEMO_LIMIT` entries); returns ``value``."""
    if len(memo) >= MEMO_LIMIT:
        memo.clear()
    memo[key] = value
    return value
