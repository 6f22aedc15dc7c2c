"""The one error every check raises: a parameter, file or flag named, with the reason."""

from __future__ import annotations


class ParameterError(ValueError):
    """A parameter is missing, unknown, of the wrong type or out of range."""

    def __init__(self, key: str, reason: str, source: str | None = None):
        self.key = key
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {reason}")
