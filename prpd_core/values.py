"""Type tests for values read from YAML, ROS parameters or metrics, shared by the simulator and the trainer."""

from __future__ import annotations


def is_number(value: object) -> bool:
    """True for an int or float that is not a bool (YAML's ``true`` is no size or weight)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def is_count(value: object) -> bool:
    """True for a positive int that is not a bool (YAML's ``true`` is no count)."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= 1


def split_evenly(total: int, parts: int) -> list[int]:
    """Split ``total`` items as evenly as possible over ``parts`` (earlier parts get the remainder)."""
    base, extra = divmod(total, parts)
    return [base + (1 if i < extra else 0) for i in range(parts)]
