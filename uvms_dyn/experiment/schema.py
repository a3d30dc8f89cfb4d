"""Scenario tables as frozen sections: each key declared once, then read, checked and written.

A section is a frozen dataclass derived from :class:`Section` whose fields are declared with
the helpers of this module, each recording the key's kind, default, bound, unit and one line
of documentation:

* :func:`text` — a string, optionally one of a fixed set of names;
* :func:`number`, :func:`optional_number`, :func:`integer` — one number with a lower bound;
* :func:`numbers` — one number per controlled joint (a read-only float array), optionally
  with a lower bound and one number standing for every joint;
* :func:`optional_numbers` — a list of numbers that may be absent (a read-only float array, or
  None);
* :func:`interval` — a time window ``[start, end]`` (a tuple);
* :func:`names` — a list of names (a tuple);
* :func:`section` — a nested table, another section (or one of several, chosen by a sibling key);
* :func:`custom` — a key with its own reader and writer (tables keyed by joint names, ...);
* :func:`derived` — not a key: a value computed while reading (the loaded arm).

:meth:`Section.from_table` reads a TOML table with these declarations, rejects unknown keys
(suggesting the nearest valid one), checks every value and then the section as a whole
(:meth:`Section.check`); :meth:`Section.to_table` writes every resolved value back as plain
TOML-ready data, so that reading what was written gives an equal section (sections compare by
that data); :func:`describe` lists every key with its kind, default, bound, unit and meaning.
The tables are read with :class:`~uvms_dyn.experiment.tomlio.Table`: every problem is a
:class:`~uvms_dyn.errors.ScenarioError` naming the file or the ``--set`` override, the dotted
key and the value.

A default may depend on what was read before it: a callable ``default(context, values)``
receives the context (the file, and the keys and sections read so far on the levels above) and
the values read so far in its own section.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple, Self

import numpy as np

from uvms_dyn.experiment.tomlio import REQUIRED, Table

Context = Mapping[str, Any]
"""What a reader sees besides its own table: ``file`` and everything read before it."""


# --------------------------------------------------------------------------- declaring keys


@dataclass(frozen=True)
class Key:
    """How one key is read, checked, written and documented (a section field's metadata).

    Attributes:
        kind: ``text``, ``number``, ``optional_number``, ``integer``, ``numbers``,
            ``optional_numbers``, ``interval``, ``names``, ``section``, ``custom`` or
            ``derived``.
        default: A value, :data:`~uvms_dyn.experiment.tomlio.REQUIRED`, or a callable
            ``default(context, values)``.
        doc: One line on what the key means.
        unit: Its unit (``s``, ``deg``, ...), or ``""``.
        choices: The valid names of a ``text`` key.
        minimum: Lower bound of a number (of every entry of ``numbers``).
        strict: Whether the bound excludes ``minimum`` itself.
        size: Length of ``numbers``: an integer, or ``size(context)``.
        scalar: Whether one number may stand for every entry of ``numbers`` (read as that
            number repeated ``size`` times; written back as one number when every entry is
            equal).
        what: What a ``names`` key lists (``joint``, ``controller``).
        nonempty: Whether a ``names`` list must hold at least one name.
        sections: The section class of a ``section`` key, or the classes by the value of
            the sibling key ``by``.
        by: See ``sections``.
        read: Reader of a ``custom`` key, ``read(table, name, context, values)``, or of a
            ``derived`` value, ``read(table, context, values)``.
        write: Writer of a ``custom`` value to plain data.
        inline: A ``custom`` mapping written into its own table instead of under its key.
    """

    kind: str
    default: Any = REQUIRED
    doc: str = ""
    unit: str = ""
    choices: tuple[str, ...] | None = None
    minimum: float | None = None
    strict: bool = True
    size: int | Callable[[Context], int] | None = None
    scalar: bool = False
    what: str = ""
    nonempty: bool = False
    sections: type[Section] | Mapping[str, type[Section]] | None = None
    by: str | None = None
    read: Callable[..., Any] | None = None
    write: Callable[[Any], Any] | None = None
    inline: bool = False

    def bound(self) -> str:
        """The key's bound or choices as text (``> 0``, ``one of [...]``), or ``""``."""
        if self.choices is not None:
            return f"one of {list(self.choices)}"
        if self.minimum is not None:
            return f"{'>' if self.strict else '>='} {self.minimum:g}"
        return ""


def _declare(key: Key, shown: bool = True) -> Any:
    if key.default is not REQUIRED and not callable(key.default):
        return field(default=key.default, metadata={"key": key}, repr=shown)
    return field(metadata={"key": key}, repr=shown)


def text(default: Any = REQUIRED, *, doc: str, choices: Sequence[str] | None = None) -> Any:
    """Declare a string key (one of ``choices`` when given)."""
    return _declare(Key("text", default, doc, choices=None if choices is None else tuple(choices)))


def number(
    default: Any = REQUIRED,
    *,
    doc: str,
    unit: str = "",
    minimum: float | None = None,
    strict: bool = True,
) -> Any:
    """Declare a finite-number key, > ``minimum`` (>= when not ``strict``)."""
    return _declare(Key("number", default, doc, unit, minimum=minimum, strict=strict))


def optional_number(
    *, doc: str, unit: str = "", minimum: float | None = None, strict: bool = True
) -> Any:
    """Declare a number key that may be absent (None)."""
    return _declare(Key("optional_number", None, doc, unit, minimum=minimum, strict=strict))


def integer(default: Any = REQUIRED, *, doc: str, minimum: int = 0) -> Any:
    """Declare an integer key >= ``minimum``."""
    return _declare(Key("integer", default, doc, minimum=minimum, strict=False))


def numbers(
    default: Any = REQUIRED,
    *,
    doc: str,
    unit: str = "",
    size: int | Callable[[Context], int] | None = None,
    minimum: float | None = None,
    strict: bool = True,
    scalar: bool = False,
) -> Any:
    """Declare a list-of-numbers key, held as a read-only float array.

    Every entry > ``minimum`` (>= when not ``strict``) when given; with ``scalar`` one
    number stands for all ``size`` entries.
    """
    return _declare(
        Key("numbers", default, doc, unit, minimum=minimum, strict=strict, size=size,
            scalar=scalar)
    )  # fmt: skip


def optional_numbers(*, doc: str, unit: str = "", size: int | None = None) -> Any:
    """Declare a list-of-numbers key that may be absent (None), held as a read-only float array."""
    return _declare(Key("optional_numbers", None, doc, unit, size=size))


def interval(default: Any = REQUIRED, *, doc: str, unit: str = "") -> Any:
    """Declare a ``[start, end]`` key, held as a tuple of two floats."""
    return _declare(Key("interval", default, doc, unit, size=2))


def names(default: Any = REQUIRED, *, doc: str, what: str, nonempty: bool = False) -> Any:
    """Declare a list-of-names key, held as a tuple of strings."""
    if isinstance(default, list):
        default = tuple(default)
    return _declare(Key("names", default, doc, what=what, nonempty=nonempty))


def section(
    sections: type[Section] | Mapping[str, type[Section]], *, doc: str, by: str | None = None
) -> Any:
    """Declare a nested table read as a section (or as ``sections[values[by]]``)."""
    return _declare(Key("section", REQUIRED, doc, sections=sections, by=by))


def custom(
    read: Callable[..., Any],
    write: Callable[[Any], Any],
    *,
    doc: str,
    unit: str = "",
    inline: bool = False,
) -> Any:
    """Declare a key with its own reader ``read(table, name, context, values)`` and writer."""
    return _declare(Key("custom", REQUIRED, doc, unit, read=read, write=write, inline=inline))


def derived(read: Callable[[Table, Context, Mapping[str, Any]], Any], *, doc: str) -> Any:
    """Declare a value that is not a key, computed while reading (not written, not compared)."""
    return _declare(Key("derived", REQUIRED, doc, read=read), shown=False)


# --------------------------------------------------------------------------- sections


def keys(cls: type[Section]) -> Iterator[tuple[str, Key]]:
    """(field name, its :class:`Key`) of every declared field of a section class."""
    for spec in fields(cls):
        key = spec.metadata.get("key")
        if key is not None:
            yield spec.name, key


@dataclass(frozen=True, eq=False)
class Section:
    """Base of the scenario's sections: read from and written to TOML tables by their keys.

    A section built in code (or by ``dataclasses.replace``) gets its values converted to
    their held types (read-only arrays, tuples) but checked only when read from a table;
    :meth:`from_table` of its :meth:`to_table` checks it. Sections compare equal when they
    write the same table.
    """

    def __post_init__(self) -> None:
        for name, key in keys(type(self)):
            value = getattr(self, name)
            if key.kind == "numbers" or (key.kind == "optional_numbers" and value is not None):
                array = np.array(value, dtype=float)
                array.setflags(write=False)
                object.__setattr__(self, name, array)
            elif key.kind == "interval":
                object.__setattr__(self, name, tuple(float(x) for x in value))
            elif key.kind == "names":
                object.__setattr__(self, name, tuple(value))

    @classmethod
    def from_table(cls, table: Table, context: Context) -> Self:
        """Read, check and build the section from its table.

        Args:
            table: The section's table.
            context: The file (``context["file"]``) and what was read before this table.

        Raises:
            ScenarioError: an unknown key, an invalid value or an inconsistent section.
        """
        values: dict[str, Any] = {}
        for name, key in keys(cls):
            values[name] = _read(table, name, key, context, values)
        table.finish()
        built = cls(**values)
        built.check(table, context)
        return built

    def check(self, table: Table, context: Context) -> None:
        """Checks of the section as a whole (raise ``table.error(...)``); none by default."""

    def to_table(self) -> dict[str, Any]:
        """Every resolved value as plain TOML-ready data (reads back to an equal section)."""
        out: dict[str, Any] = {}
        for name, key in keys(type(self)):
            value = getattr(self, name)
            optional = key.kind in ("optional_number", "optional_numbers")
            if key.kind == "derived" or (optional and value is None):
                continue
            if key.kind == "custom":
                written = key.write(value)  # type: ignore[misc]
                if key.inline:
                    out.update(written)
                else:
                    out[name] = written
            elif key.kind == "section":
                out[name] = value.to_table()
            elif key.kind == "numbers" and key.scalar and _uniform(value):
                out[name] = float(value.flat[0])
            elif key.kind in ("numbers", "optional_numbers", "interval"):
                out[name] = [float(x) for x in value]
            elif key.kind == "names":
                out[name] = list(value)
            elif key.kind in ("number", "optional_number"):
                out[name] = float(value)
            else:
                out[name] = value
        return out

    def __eq__(self, other: object) -> bool:
        if type(self) is not type(other):
            return NotImplemented
        return self.to_table() == other.to_table()  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]


def _uniform(value: np.ndarray) -> bool:
    """Whether an array has entries and all are equal (a ``scalar`` key writes one number)."""
    return bool(value.size) and bool(np.all(value == value.flat[0]))


def _read(table: Table, name: str, key: Key, context: Context, values: dict[str, Any]) -> Any:
    default = key.default(context, values) if callable(key.default) else key.default
    if key.kind == "text":
        return table.text(name, default, key.choices)
    if key.kind == "number":
        return table.number(name, default, key.minimum, key.strict)
    if key.kind == "optional_number":
        return table.optional_number(name, key.minimum, key.strict)
    if key.kind == "integer":
        return table.integer(name, default, int(key.minimum or 0))
    if key.kind in ("numbers", "interval"):
        size = key.size(context) if callable(key.size) else key.size
        return table.numbers(name, size, default, key.minimum, key.strict, key.scalar)
    if key.kind == "optional_numbers":
        return table.optional_numbers(name, key.size)  # type: ignore[arg-type]
    if key.kind == "names":
        return table.names(name, default, key.what, key.nonempty)
    if key.kind == "section":
        chosen = key.sections[values[key.by]] if key.by is not None else key.sections  # type: ignore[index]
        return chosen.from_table(table.table(name), {**context, **values})  # type: ignore[union-attr]
    if key.kind == "custom":
        return key.read(table, name, context, values)  # type: ignore[misc]
    if key.kind == "derived":
        return key.read(table, context, values)  # type: ignore[misc]
    raise ValueError(f"unknown key kind {key.kind!r}")


# --------------------------------------------------------------------------- documenting


class KeyDoc(NamedTuple):
    """One key of a section, as a reference table row.

    Attributes:
        key: The dotted key (``simulation.duration``; ``water.current.*`` for free keys).
        kind: How it is read (see :class:`Key`).
        default: Its default as text: a value, ``required``, ``absent`` or ``see doc``.
        bound: Its bound or choices, or ``""``.
        unit: Its unit, or ``""``.
        doc: What it means.
        when: The condition under which the key exists (``kind = 'sine'``), or ``""``.
    """

    key: str
    kind: str
    default: str
    bound: str
    unit: str
    doc: str
    when: str = ""


def describe(cls: type[Section], prefix: str = "", when: str = "") -> list[KeyDoc]:
    """Every key of a section class and of its nested sections, in reading order."""
    rows: list[KeyDoc] = []
    for name, key in keys(cls):
        if key.kind == "derived":
            continue
        if key.kind == "section":
            if key.by is None:
                rows += describe(key.sections, f"{prefix}{name}.", when)  # type: ignore[arg-type]
                continue
            for choice, chosen in key.sections.items():  # type: ignore[union-attr]
                rows += describe(chosen, f"{prefix}{name}.", f"{prefix}{key.by} = {choice!r}")
            continue
        if callable(key.default) or key.kind == "custom":
            default = "see doc"
        elif key.default is REQUIRED:
            default = "required"
        elif key.default is None:
            default = "absent"
        else:
            default = repr(list(key.default) if isinstance(key.default, tuple) else key.default)
        dotted = f"{prefix}*" if key.inline else f"{prefix}{name}"
        rows.append(KeyDoc(dotted, key.kind, default, key.bound(), key.unit, key.doc, when))
    return rows
