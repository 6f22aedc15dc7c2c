"""Packed tables shared by Python and the Taichi kernels, each declared once.

A :class:`Layout` is the ordered list of a table's columns with their units.
Everything else comes from it: the column index a kernel uses
(``MEMBER.speed_m_s`` is a plain int, so Taichi compiles it as a constant), the
count that sizes an array, the packing of a row from named values, and the
labels of a result. Adding a column is one line in one place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Column:
    name: str
    unit: str
    doc: str = ""


class Layout:
    """The columns of one packed table, in order; ``layout.<name>`` is that column's index."""

    def __init__(self, title: str, columns):
        object.__setattr__(self, "title", title)
        cols = tuple(Column(*c) if not isinstance(c, Column) else c for c in columns)
        names = [c.name for c in cols]
        if len(set(names)) != len(names):
            raise ValueError(f"{title}: duplicate column names in {names}")
        object.__setattr__(self, "columns", cols)
        object.__setattr__(self, "_names", tuple(names))
        for index, name in enumerate(names):
            if name in self.__dict__ or hasattr(Layout, name):
                raise ValueError(f"{title}: column name {name!r} clashes with an attribute of the layout")
            object.__setattr__(self, name, index)

    def __setattr__(self, name, value):
        raise AttributeError("a layout is declared once and never changed")

    @property
    def count(self) -> int:
        return len(self.columns)

    @property
    def names(self) -> tuple:
        return self._names

    @property
    def units(self) -> tuple:
        return tuple(c.unit for c in self.columns)

    def label(self, name: str) -> str:
        unit = self.columns[getattr(self, name)].unit
        return f"{name} ({unit})" if unit and unit != "-" else name

    def pack(self, **values) -> np.ndarray:
        """One row (``count`` floats) from every column's value, by name."""
        if len(values) != self.count or any(n not in values for n in self._names):
            missing = [n for n in self._names if n not in values]
            unknown = [n for n in values if n not in self._names]
            raise ValueError(f"{self.title}: missing columns {missing}, unknown columns {unknown}")
        return np.array([values[n] for n in self._names], dtype=np.float64)

    def unpack(self, table) -> dict:
        """Column name -> the column (the last axis of ``table`` indexed by this layout)."""
        table = np.asarray(table)
        if table.shape[-1] != self.count:
            raise ValueError(f"{self.title}: the last axis must have {self.count} columns, got {table.shape}")
        return {name: table[..., i] for i, name in enumerate(self.names)}

    def __repr__(self):
        return f"Layout({self.title!r}, {', '.join(self.names)})"


PLASTIC_VERDICTS = ("surface_plastic_flow", "subsurface_yield", "above_shakedown")
"""What each margin answers: plastic flow at the surface (the paper's question), first yield anywhere (below
the surface here), and the shakedown limit (ratchetting; the lower of the perfectly plastic and kinematic-
hardening limits)."""
YIELD_LAWS = ("mean", "low")
"""The yield law at its mean and at its mean less one standard error."""
PLASTIC_MARGINS = tuple(f"{verdict}_{law}" for verdict in PLASTIC_VERDICTS for law in YIELD_LAWS)
"""The plasticity margins a passage reports (physics.plasticity.plastic_margins, the kernel's table
engine.state, the result's columns results.schema), each verdict under each law. Declared here, apart from the
physics, so that reading a result needs no Taichi."""
