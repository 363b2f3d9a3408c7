"""Parse ``--from`` / ``--to`` states: ``a,b,c`` in STATE order or ``name=value`` pairs."""

from __future__ import annotations

import numpy as np

from ..spec.expressions import parse_expression


class StateSyntaxError(ValueError):
    """A state argument that cannot be read; the message says what was expected."""


def parse_state(text: str, names, what="--from") -> np.ndarray:
    """Values may be expressions of numbers and pi (``-pi/4``); never evaluated as Python."""
    parts = [p.strip() for p in text.split(",") if p.strip()]
    values: dict = {}
    if parts and all("=" in p for p in parts):
        for part in parts:
            key, _, value = part.partition("=")
            key = key.strip()
            if key not in names:
                raise StateSyntaxError(f"{what}: unknown state {key!r}; the state is ({', '.join(names)})")
            values[key] = _number(value, what, key)
        missing = [n for n in names if n not in values]
        if missing:
            raise StateSyntaxError(f"{what}: missing {', '.join(missing)} (give all of {', '.join(names)})")
        return np.array([values[n] for n in names])
    if len(parts) != len(names):
        raise StateSyntaxError(f"{what}: expected {len(names)} comma-separated values in the order "
                               f"({', '.join(names)}) or name=value pairs; got {len(parts)}")
    return np.array([_number(p, what, n) for p, n in zip(parts, names)])


def _number(text, what, name) -> float:
    try:
        return float(parse_expression(text.strip(), {}, key_path=f"{what} {name}"))
    except Exception as err:  # SpecError from the parser, or a non-real value
        raise StateSyntaxError(f"{what}: {name} = {text.strip()!r} is not a number or a constant "
                               f"expression such as -pi/4 ({err})") from None
