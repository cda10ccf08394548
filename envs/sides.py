"""The two feet's names and order: every (2, ...) array in the project is [left, right]."""

SIDES: tuple[str, str] = ("left", "right")


def side_index(side: str) -> int:
    """0 for ``"left"``, 1 for ``"right"``; a ``ValueError`` naming the value otherwise."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return SIDES.index(side)
