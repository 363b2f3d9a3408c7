"""The one error type of the spec layer, and helpers to word its parts."""

import re

_PLAIN_KEY = re.compile(r"[A-Za-z0-9_\-]+")


class SpecError(Exception):
    """A problem in a spec, pinned to a place in it.

    Attributes: ``file`` (the path as given, or None), ``line`` (1-based, or None),
    ``key_path`` (like ``fingers[0].radius``; "" is the document root), ``expected``,
    ``got`` (or None) and ``hint`` (or None).  ``str(err)`` reads::

        FILE:LINE: KEYPATH: expected EXPECTED; got GOT
          hint: HINT
    """

    def __init__(self, file, line, key_path, expected, got=None, hint=None):
        super().__init__(file, line, key_path, expected, got, hint)
        self.file = file
        self.line = line
        self.key_path = key_path
        self.expected = expected
        self.got = got
        self.hint = hint

    def __str__(self):
        location = self.file if self.file is not None else "<spec>"
        if self.line is not None:
            location += f":{self.line}"
        message = f"{location}: {self.key_path or 'top level'}: expected {self.expected}"
        if self.got is not None:
            message += f"; got {self.got}"
        if self.hint:
            message += f"\n  hint: {self.hint}"
        return message


def format_key_path(path: tuple) -> str:
    """``('fingers', 0, 'radius')`` -> ``'fingers[0].radius'``; ``()`` -> ``''``."""
    text = ""
    for part in path:
        if isinstance(part, int):
            text += f"[{part}]"
        elif not _PLAIN_KEY.fullmatch(part):
            text += f"[{part!r}]"
        else:
            text += f".{part}" if text else part
    return text


def clip(text: str, limit: int = 60) -> str:
    """``text`` cut to ``limit`` characters, marking the cut with '...'."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def describe_value(value) -> str:
    """A short, readable description of a loaded YAML value for the 'got' part."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{str(value).lower()} (a boolean)"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, str):
        return repr(clip(value))
    if isinstance(value, list):
        return f"a list of {len(value)} item{'' if len(value) == 1 else 's'}"
    if isinstance(value, dict):
        return "a mapping"
    return f"{clip(repr(value))} (a {type(value).__name__})"
