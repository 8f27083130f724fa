"""Scenario tables in which every field is explicit: the one check that none is missing or unknown."""

from __future__ import annotations

from typing import Iterable


def exact_fields(table: dict, names: Iterable[str], where: str, error: type[Exception]) -> None:
    """Raise ``error`` naming ``where`` and the fields when ``table`` lacks one of ``names`` or has another."""
    names = list(names)
    missing = [n for n in names if n not in table]
    if missing:
        raise error(f"{where}: missing field(s) {', '.join(missing)}")
    unknown = [k for k in table if k not in names]
    if unknown:
        raise error(f"{where}: unknown field(s) {', '.join(unknown)}")
