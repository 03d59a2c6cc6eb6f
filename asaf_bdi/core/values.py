"""Runtime values: numbers, strings, booleans and atoms. Terms are flat: a belief's
arguments are values, never nested structures, so unification is a comparison."""

from __future__ import annotations

import importlib
import math

from ..lang.ast import fmt_string  # how the plan language writes a string


class Atom:
    """An interned symbol such as ``future`` or ``constrained``. Compared by identity."""

    __slots__ = ("name",)
    _table: dict[str, "Atom"] = {}

    def __new__(cls, name: str) -> "Atom":
        atom = cls._table.get(name)
        if atom is None:
            atom = object.__new__(cls)
            atom.name = name
            cls._table[name] = atom
        return atom

    def __repr__(self) -> str:
        return self.name

    def __reduce__(self):
        return (Atom, (self.name,))


def type_name(value) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, (int, float)):
        return "number"
    if isinstance(value, str):
        return "string"
    if isinstance(value, Atom):
        return "atom"
    return type(value).__name__


# Exact Python types that fit each declared type: the fast path of argument checks.
FAST_TYPES = {"number": {int, float}, "string": {str}, "atom": {Atom}, "bool": {bool},
              "text": {str, Atom}}


def conforms(value, wanted: str) -> bool:
    """Does ``value`` fit a declared argument type (number, string, atom, bool, any)?"""
    if wanted == "any":
        return True
    if wanted == "text":  # a string or an atom: names such as chains and joints
        return isinstance(value, (str, Atom))
    return type_name(value) == wanted


_FLOAT_TEXT: dict = {}  # float -> repr: a reading's value is shown in several literals


def orjson_module():
    """orjson where it is installed (the ``fast`` extra), else None."""
    try:  # import_module: the import system's own answer, compiled too (a module set
        # to None in sys.modules is not installed, and raises ImportError)
        return importlib.import_module("orjson")
    except ImportError:
        return None


_ORJSON = orjson_module()
_JSON_FLOAT = None if _ORJSON is None else _ORJSON.dumps


def float_text(value: float) -> str:
    """``repr(value)`` of a finite float, the same text, made faster where it can be.
    For 1e-4 <= |value| < 1e16, repr writes the shortest decimal that reads back as the
    value, in fixed notation; orjson writes the same shortest digits, about 8 times faster
    (100 against 790 ns here), and its text is used when it is in fixed notation too (a
    point, no exponent). Anything else is repr's. tests/test_properties.py checks the two
    agree for any float."""
    dumps = _JSON_FLOAT
    if dumps is not None and 1e-4 <= abs(value) < 1e16:
        text = dumps(value).decode()
        if "." in text and "e" not in text and "E" not in text:
            return text
    return repr(value)


def show(value) -> str:
    """Plan-language text of a value."""
    t = type(value)
    if t is float:  # the common case, first
        text = _FLOAT_TEXT.get(value)
        if text is not None:
            return text
        if math.isfinite(value):
            text = float_text(value)
            if value:  # not 0.0, which would find -0.0's text (they are equal keys)
                if len(_FLOAT_TEXT) >= _SHOWN_MAX:
                    _FLOAT_TEXT.clear()
                _FLOAT_TEXT[value] = text
            return text
    elif t is int:
        return repr(value)
    if t is Atom:
        return value.name
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return fmt_string(value)
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    return repr(value)


_SHOWN_MAX = 4096  # float texts show keeps, at most


def show_literal(state: str, name: str, args: tuple) -> str:
    """The plan-language text of the literal ``name(args)`` in belief state ``state``.
    (A trace record shows one reading's argument tuple in its percept, event, goal and
    steps: CycleTrace.to_dict makes each text once a record, trace._literal.)"""
    head = "" if state == "current" else state + " "
    if not args:
        return head + name
    if len(args) == 1:
        return f"{head}{name}({show(args[0])})"
    return f"{head}{name}({', '.join([show(a) for a in args])})"


def to_json(value):
    """JSON form of a value: atoms become their name, non-finite floats a string."""
    if isinstance(value, Atom):
        return value.name
    if isinstance(value, float) and not math.isfinite(value):
        return show(value)
    return value
