"""TOML tables read with errors that name their source, and plain data written back as TOML.

:class:`Table` reads one table of a scenario: typed values with their bounds, the keys
asked for recorded so that :meth:`Table.finish` rejects the others (suggesting the nearest
valid key), and every error a :class:`~uvms_dyn.errors.ScenarioError` naming where the value
came from (:class:`Sources`: the file, or the ``--set`` override that set it), the dotted key
and the value. :func:`read_toml` reads a file, every failure (unreadable, not UTF-8, not
TOML) one such error naming the file; :func:`toml_text` writes plain data with ``tomli-w``,
refusing what no key would read back (nan, inf, other types).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from uvms_dyn.errors import ScenarioError, UvmsError, did_you_mean

REQUIRED: Any = object()
"""Default of a key that has none: the key must be given."""


# --------------------------------------------------------------------------- reading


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
        if _beyond(value, minimum, strict):
            raise self.error(self.key(name), value, f"must be {_bound(minimum, strict)}")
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

    def numbers(
        self,
        name: str,
        size: int | None,
        default: Any = REQUIRED,
        minimum: float | None = None,
        strict: bool = True,
        scalar: bool = False,
    ) -> list[float]:
        """A list of finite numbers, of length ``size`` when given.

        Every entry > ``minimum`` (>= when not ``strict``) when given; with ``scalar`` (and a
        ``size``) one number stands for all ``size`` entries and is read as that list.
        """
        value = self.raw(name, None if default is REQUIRED else default)
        if value is None:
            raise self.error(self.key(name), value, "is required")
        if scalar and size is not None and _finite(value):
            if _beyond(value, minimum, strict):
                raise self.error(self.key(name), value, f"must be {_bound(minimum, strict)}")
            return [float(value)] * size
        if not isinstance(value, list) or not all(_finite(x) for x in value):
            expected = "a finite number or a list" if scalar else "a list"
            raise self.error(self.key(name), value, f"expected {expected} of finite numbers")
        if size is not None and len(value) != size:
            expected = f"one number or {size} numbers" if scalar else f"{size} numbers"
            raise self.error(self.key(name), value, f"expected {expected}, got {len(value)}")
        if any(_beyond(x, minimum, strict) for x in value):
            message = f"every number must be {_bound(minimum, strict)}"
            raise self.error(self.key(name), value, message)
        return [float(x) for x in value]

    def optional_numbers(self, name: str, size: int | None) -> list[float] | None:
        """A list of numbers as :meth:`numbers`, or None when absent."""
        if self.data.get(name) is None:
            self.known.append(name)
            return None
        return self.numbers(name, size)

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


def _finite(value: Any) -> bool:
    """Whether ``value`` is one finite number (an int or a float, not a bool)."""
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _beyond(value: float, minimum: float | None, strict: bool) -> bool:
    """Whether ``value`` breaks the bound > ``minimum`` (>= when not ``strict``; None: none)."""
    return minimum is not None and (value < minimum or (strict and value == minimum))


def _bound(minimum: float | None, strict: bool) -> str:
    """The bound as text: ``> 0``, ``>= 0``."""
    return f"{'>' if strict else '>='} {minimum:g}"


def read_toml(path: Path, error: type[UvmsError] = ScenarioError) -> dict[str, Any]:
    """The top-level table of a TOML file; every way of failing is one ``error`` naming it.

    Args:
        path: The file.
        error: The :class:`~uvms_dyn.errors.UvmsError` subclass raised.

    Raises:
        UvmsError: (of class ``error``) the file cannot be read (a directory, no
            permission), is not UTF-8 (the message gives the first bad byte and its line),
            or is not TOML (the parser's line and column).
    """
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read the file: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        raise error(
            f"{path}: not UTF-8 text: byte 0x{raw[exc.start]:02x} at line {line} "
            f"(offset {exc.start}); save the file as UTF-8"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: malformed TOML: {exc}") from None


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
