"""Scenario tables as frozen sections: each key declared once, then read, checked and written.

A section is a frozen dataclass derived from :class:`Section` whose fields are declared with
the helpers of this module, each recording the key's kind, default, bound, unit and one line
of documentation:

* :func:`text` — a string, optionally one of a fixed set of names;
* :func:`number`, :func:`optional_number`, :func:`integer` — one number with a lower bound;
* :func:`numbers` — one number per controlled joint (a read-only float array);
* :func:`interval` — a time window ``[start, end]`` (a tuple);
* :func:`names` — a list of names (a tuple);
* :func:`section` — a nested table, another section (or one of several, chosen by a sibling key);
* :func:`custom` — a key with its own reader and writer (tables keyed by joint names, ...);
* :func:`derived` — not a key: a value computed while reading (the loaded arm).

:meth:`Section.from_table` reads a TOML table with these declarations, rejects unknown keys
(suggesting the nearest valid one), checks every value and then the section as a whole
(:meth:`Section.check`); :meth:`Section.to_table` writes every resolved value back as plain
TOML-ready data, so that reading what was written gives an equal section (sections compare by
that data). :func:`toml_text` writes such data as TOML; :func:`describe` lists every key with
its kind, default, bound, unit and meaning. Every problem is a
:class:`~uvms_dyn.errors.ScenarioError` naming the file or the ``--set`` override
(:class:`Sources`), the dotted key and the value.

A default may depend on what was read before it: a callable ``default(context, values)``
receives the context (the file, and the keys and sections read so far on the levels above) and
the values read so far in its own section.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, NamedTuple, Self

import numpy as np
import tomli_w

from uvms_dyn.errors import ScenarioError, did_you_mean

REQUIRED: Any = object()
"""Default of a key that has none: the key must be given."""

Context = Mapping[str, Any]
"""What a reader sees besides its own table: ``file`` and everything read before it."""


# --------------------------------------------------------------------------- where values come from


@dataclass
class Sources:
    """Where each value came from: the file, or a ``--set`` override.

    Attributes:
        file: The scenario file (or a description such as ``<scenario>``).
        overrides: Dotted key → the override text that set it.
    """

    file: str
    overrides: dict[str, str] = field(default_factory=dict)

    def where(self, key: str) -> str:
        """The file, with the override that set ``key`` (or a table above it), if any."""
        for prefix, text in self.overrides.items():
            if key == prefix or key.startswith(prefix + "."):
                return f"{self.file}: --set {text}"
        return self.file


class Table:
    """One TOML table being read: records the keys asked for, names the source on errors.

    Args:
        data: The table's raw data (a mapping, else an error).
        prefix: Dotted prefix of its keys (``"simulation."``; ``""`` at the top).
        sources: Where the values came from.

    Raises:
        ScenarioError: ``data`` is not a table.
    """

    def __init__(self, data: Any, prefix: str, sources: Sources):
        self.prefix = prefix
        self.sources = sources
        if not isinstance(data, Mapping):
            raise self.error(prefix.rstrip("."), data, "must be a table")
        self.data = data
        self.known: list[str] = []

    def key(self, name: str) -> str:
        """The dotted key of ``name`` in this table."""
        return f"{self.prefix}{name}"

    def error(self, key: str, value: Any, message: str) -> ScenarioError:
        """The error for ``key = value``, naming where the value came from."""
        return ScenarioError(f"{self.sources.where(key)}: key {key!r} = {value!r}: {message}")

    def raw(self, name: str, default: Any = None) -> Any:
        """The unchecked value of ``name`` (``default`` when absent); marks the key known."""
        self.known.append(name)
        return self.data.get(name, default)

    def table(self, name: str) -> Table:
        """The sub-table ``name`` (empty when absent)."""
        return Table(self.raw(name, {}), self.key(name) + ".", self.sources)

    def text(self, name: str, default: Any, choices: Sequence[str] | None = None) -> str:
        """A string, one of ``choices`` when given."""
        value = self.raw(name, None if default is REQUIRED else default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if not isinstance(value, str):
            raise self.error(self.key(name), value, "expected a string")
        if choices is not None and value not in choices:
            hint = did_you_mean(value, choices)
            raise self.error(self.key(name), value, f"unknown name{hint}; valid: {list(choices)}")
        return value

    def number(
        self, name: str, default: Any, minimum: float | None = None, strict: bool = True
    ) -> float:
        """A finite number, > ``minimum`` (>= when not ``strict``)."""
        value = self.raw(name, None if default is REQUIRED else default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if (
            isinstance(value, bool)
            or not isinstance(value, int | float)
            or not math.isfinite(value)
        ):
            raise self.error(self.key(name), value, "expected a finite number")
        if minimum is not None and (value < minimum or (strict and value == minimum)):
            relation = ">" if strict else ">="
            raise self.error(self.key(name), value, f"must be {relation} {minimum:g}")
        return float(value)

    def optional_number(
        self, name: str, minimum: float | None = None, strict: bool = True
    ) -> float | None:
        """A number as :meth:`number`, or None when absent."""
        if self.data.get(name) is None:
            self.known.append(name)
            return None
        return self.number(name, REQUIRED, minimum, strict)

    def integer(self, name: str, default: Any, minimum: int = 0) -> int:
        """An integer >= ``minimum``."""
        value = self.raw(name, None if default is REQUIRED else default)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.error(self.key(name), value, f"expected an integer >= {minimum}")
        return value

    def numbers(self, name: str, size: int | None, default: Any = REQUIRED) -> list[float]:
        """A list of finite numbers, of length ``size`` when given."""
        value = self.raw(name, None if default is REQUIRED else default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if not isinstance(value, list) or not all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            for x in value
        ):
            raise self.error(self.key(name), value, "expected a list of finite numbers")
        if size is not None and len(value) != size:
            raise self.error(self.key(name), value, f"expected {size} numbers, got {len(value)}")
        return [float(x) for x in value]

    def names(self, name: str, default: Any, what: str, nonempty: bool) -> list[str]:
        """A list of strings (non-empty when ``nonempty``)."""
        value = self.raw(name, None if default is REQUIRED else list(default))
        if (
            not isinstance(value, list)
            or (nonempty and not value)
            or not all(isinstance(x, str) for x in value)
        ):
            article = "a non-empty" if nonempty else "a"
            raise self.error(self.key(name), value, f"expected {article} list of {what} names")
        return list(value)

    def finish(self) -> None:
        """Reject keys nobody asked for, suggesting the nearest valid key."""
        for name in self.data:
            if name not in self.known:
                hint = did_you_mean(self.key(name), [self.key(k) for k in self.known])
                raise ScenarioError(
                    f"{self.sources.where(self.key(name))}: unknown key {self.key(name)!r}"
                    f"{hint}; valid keys here: {[self.key(k) for k in self.known]}"
                )


# --------------------------------------------------------------------------- declaring keys


@dataclass(frozen=True)
class Key:
    """How one key is read, checked, written and documented (a section field's metadata).

    Attributes:
        kind: ``text``, ``number``, ``optional_number``, ``integer``, ``numbers``, ``interval``,
            ``names``, ``section``, ``custom`` or ``derived``.
        default: A value, :data:`REQUIRED`, or a callable ``default(context, values)``.
        doc: One line on what the key means.
        unit: Its unit (``s``, ``deg``, ...), or ``""``.
        choices: The valid names of a ``text`` key.
        minimum: Lower bound of a number.
        strict: Whether the bound excludes ``minimum`` itself.
        size: Length of ``numbers``: an integer, or ``size(context)``.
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
) -> Any:
    """Declare a list-of-numbers key, held as a read-only float array."""
    return _declare(Key("numbers", default, doc, unit, size=size))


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

    Sections compare equal when they write the same table (:meth:`to_table`).
    """

    def __post_init__(self) -> None:
        for name, key in keys(type(self)):
            value = getattr(self, name)
            if key.kind == "numbers":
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
            if key.kind == "derived" or (key.kind == "optional_number" and value is None):
                continue
            if key.kind == "custom" and key.write is not None:
                written = key.write(value)
                if key.inline:
                    out.update(written)
                else:
                    out[name] = written
            elif key.kind == "section":
                out[name] = value.to_table()
            elif key.kind in ("numbers", "interval"):
                out[name] = [float(x) for x in value]
            elif key.kind == "names":
                out[name] = list(value)
            elif key.kind in ("number", "optional_number"):
                out[name] = float(value)
            else:
                out[name] = value
        return out

    def __eq__(self, other: object) -> bool:
        return type(self) is type(other) and self.to_table() == other.to_table()  # type: ignore[attr-defined]

    __hash__ = None  # type: ignore[assignment]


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
        return table.numbers(name, size, default)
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
            default = repr(_plain(key.default, [name]))
        dotted = f"{prefix}*" if key.inline else f"{prefix}{name}"
        rows.append(KeyDoc(dotted, key.kind, default, key.bound(), key.unit, key.doc, when))
    return rows


# --------------------------------------------------------------------------- writing


def toml_text(data: Mapping[str, Any]) -> str:
    """TOML text of plain data, such as a scenario's :meth:`Section.to_table` (``tomli-w``).

    Numpy scalars and arrays are written as numbers and lists.

    Raises:
        ScenarioError: a non-finite number (TOML would hold nan or inf, which no key
            accepts back) or a value of a type TOML cannot hold.
    """
    return tomli_w.dumps(_plain(data, []))


def _plain(value: Any, path: list[str]) -> Any:
    where = ".".join(path) or "<scenario>"
    if isinstance(value, Mapping):
        return {str(k): _plain(v, [*path, str(k)]) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [_plain(v, path) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"{where}: cannot write the non-finite number {value}")
    if not isinstance(value, str | bool | int | float):
        raise ScenarioError(f"{where}: cannot write a {type(value).__name__} as TOML")
    return value
