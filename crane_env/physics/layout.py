"""Named layouts of flat arrays: the contract between the compiled kernels and Python, written as data.

The numba kernels work on flat float64 arrays (a state, an observation, an info buffer, ...). Each
array's layout is one :class:`Layout`, an ordered table of :class:`Field` entries (name, width, unit,
description, bounds). Everything else is derived from that table: the integer offsets the kernels
compile in (module-level ``int`` constants, which numba freezes as compile-time constants), the
slices Python reads, the names of the single entries, bounds, and the markdown tables in the
docstrings and the README. Adding a field is a one-line change to its table.

Example:
    >>> POINT = Layout("point", [Field("position", 3, "m"), Field("speed", 1, "m/s")])
    >>> POINT.offset("speed"), POINT.size, POINT.entry_names[:2]
    (3, 4, ('position_x', 'position_y'))
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

__all__ = ["Field", "Layout"]

_XYZ = ("x", "y", "z")


@dataclass(frozen=True)
class Field:
    """One named block of a flat array.

    Args:
        name: the block's name (a Python identifier).
        width: number of float entries (>= 1).
        unit: SI unit, ``"-"`` for dimensionless; one for all entries, or one per entry (tuple).
        description: what it is, for the generated tables.
        components: names of the single entries; by default the name itself (width 1),
            ``name_x, name_y, name_z`` (width 3) or ``name_0 ... name_{n-1}``.
        low, high: bounds, a number for every entry, or a key that the layout's user resolves
            (for example ``"joint_limits"``, which depends on the crane); ``None``: unbounded.
    """

    name: str
    width: int = 1
    unit: str | tuple[str, ...] = "-"
    description: str = ""
    components: tuple[str, ...] = ()
    low: float | str | None = None
    high: float | str | None = None

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"name: expected an identifier, got {self.name!r}")
        if self.width < 1:
            raise ValueError(f"width: expected >= 1 for field {self.name!r}, got {self.width}")
        if self.components and len(self.components) != self.width:
            raise ValueError(f"components: field {self.name!r} has width {self.width}, got {self.components}")
        if isinstance(self.unit, tuple) and len(self.unit) != self.width:
            raise ValueError(f"unit: field {self.name!r} has width {self.width}, got {self.unit}")

    @property
    def entry_names(self) -> tuple[str, ...]:
        """The names of the single entries, in order."""
        if self.components:
            return self.components
        if self.width == 1:
            return (self.name,)
        if self.width == 3:
            return tuple(f"{self.name}_{c}" for c in _XYZ)
        return tuple(f"{self.name}_{i}" for i in range(self.width))

    @property
    def units(self) -> tuple[str, ...]:
        """The unit of every entry."""
        return self.unit if isinstance(self.unit, tuple) else (self.unit,) * self.width


class Layout:
    """An ordered table of :class:`Field` entries laid end to end in one flat array.

    Args:
        name: what the array is (used in error messages and tables).
        fields: the blocks, in array order; names must be unique.
    """

    def __init__(self, name: str, fields: Sequence[Field]) -> None:
        self.name = name
        self.fields: tuple[Field, ...] = tuple(fields)
        self._offsets: dict[str, int] = {}
        offset = 0
        for f in self.fields:
            if f.name in self._offsets:
                raise ValueError(f"{name}: field {f.name!r} appears twice")
            self._offsets[f.name] = offset
            offset += f.width
        self.size: int = offset
        self.entry_names: tuple[str, ...] = tuple(n for f in self.fields for n in f.entry_names)
        if len(set(self.entry_names)) != len(self.entry_names):
            raise ValueError(f"{name}: entry names are not unique")
        self._entry_index = {n: i for i, n in enumerate(self.entry_names)}

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, {len(self.fields)} fields, size {self.size})"

    def __iter__(self) -> Iterator[Field]:
        return iter(self.fields)

    def __len__(self) -> int:
        return len(self.fields)

    def __contains__(self, name: object) -> bool:
        return name in self._offsets

    def __getitem__(self, name: str) -> Field:
        for f in self.fields:
            if f.name == name:
                return f
        raise KeyError(f"{self.name}: no field {name!r}; fields are {[f.name for f in self.fields]}")

    def offset(self, name: str) -> int:
        """Index of the field's first entry."""
        try:
            return self._offsets[name]
        except KeyError:
            raise KeyError(f"{self.name}: no field {name!r}; fields are {list(self._offsets)}") from None

    def end(self, name: str) -> int:
        """One past the field's last entry."""
        return self.offset(name) + self[name].width

    def slice(self, name: str) -> slice:
        """The field's entries as a slice of the array."""
        return slice(self.offset(name), self.end(name))

    def index(self, entry_name: str) -> int:
        """Index of one entry, by its entry name (see :attr:`Field.entry_names`)."""
        try:
            return self._entry_index[entry_name]
        except KeyError:
            raise KeyError(f"{self.name}: no entry {entry_name!r}") from None

    def prefix(self, last: str) -> Layout:
        """The layout of the fields up to and including ``last`` (an array's shorter variant)."""
        names = [f.name for f in self.fields]
        return Layout(self.name, self.fields[: names.index(last) + 1])

    def markdown(self, *, bounds: bool = False) -> str:
        """The layout as a markdown table: index range, entry names, description, unit."""
        head = "| Index | Name | Description | Unit |"
        rule = "|---|---|---|---|"
        if bounds:
            head, rule = head + " Bounds |", rule + "---|"
        rows = [head, rule]
        for f in self.fields:
            start = self.offset(f.name)
            index = str(start) if f.width == 1 else f"{start}–{start + f.width - 1}"
            names = ", ".join(f"`{n}`" for n in f.entry_names)
            units = f.units
            unit = units[0] if len(set(units)) == 1 else ", ".join(units)
            row = f"| {index} | {names} | {f.description} | {unit} |"
            if bounds:
                row += f" {_bound_text(f)} |"
            rows.append(row)
        return "\n".join(rows)


def _bound_text(f: Field) -> str:
    if f.low is None and f.high is None:
        return "-"
    if isinstance(f.low, (int, float)) and isinstance(f.high, (int, float)) and f.low == -f.high:
        return f"±{f.high:g}"
    return f"{_one(f.low)} … {_one(f.high)}"


def _one(value: float | str | None) -> str:
    if value is None:
        return "-"
    if isinstance(value, str):
        return value.replace("_", " ")
    return f"{value:g}"
