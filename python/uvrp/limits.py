"""The limits every edge of uvrp checks against, in one place (the engine has its own copies of
the numeric ranges of problem data: `crates/engine/src/problem.rs`)."""

import functools
import inspect
import json
import math
import operator
import re
import reprlib
import sys
from numbers import Integral, Real
from typing import Any

import numpy as np

from .errors import UvrpError

#: Seeds are unsigned 64-bit integers everywhere (numpy's SeedSequence and the engine).
MAX_SEED = 2**64 - 1
#: Iteration limits and integer solver parameters are 64-bit unsigned integers in the engine.
MAX_COUNT = 2**64 - 1
#: How deep a JSON file may nest (a problem file needs 4 levels; Python's parser fails near 1,000).
MAX_DEPTH = 64
#: The largest integer a float holds: the numbers of a file must fit one.
LARGEST_FLOAT = int(sys.float_info.max)
#: The longest time limit anywhere (s, about four months): beyond it, limits are typing mistakes.
MAX_TIME_LIMIT_S = 1e7


def check_seconds(name: str, value: Any) -> float:
    """A number of seconds in [0, MAX_TIME_LIMIT_S]."""
    seconds = finite(value)
    if seconds is None or not 0.0 <= seconds <= MAX_TIME_LIMIT_S:
        raise UvrpError(f"{name}: must be a number of seconds in [0, {MAX_TIME_LIMIT_S:g}], got {shown(value)}")
    return seconds


def shown(value: Any, json_words: bool = False) -> str:
    """`value` for an error message, short whatever it is: a huge integer in exponent form (its
    digits alone can fill a screen, and past 4,300 of them Python refuses to print it), and a
    container bounded however large or self-similar it is (a YAML alias can make a small file
    stand for a huge list, which `repr` would write out in full). With `json_words`, strings,
    true, false and null are spelled as in JSON (for values read from a file)."""
    try:
        return cut((_JsonShort() if json_words else _Short()).repr(value))
    except Exception:  # noqa: BLE001 - a value whose own methods raise while it is shown
        return f"a {type(value).__name__}"


def cut(text: str) -> str:
    """`text` on one line of at most 60 characters, so that an error message stays one line."""
    text = _LINE_BREAKS.sub(" ", text[:1000])  # cut first: the pattern is slow on long runs of spaces
    return text if len(text) <= 60 else text[:57] + "..."


_LINE_BREAKS = re.compile(r"\s*[\r\n\v\f\x1c-\x1e\x85\u2028\u2029]\s*")


def _huge(value: int) -> str:
    if value.bit_length() <= 1000:
        return f"{float(value):.6g}"
    return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1:,} digits"


class _Short(reprlib.Repr):
    """Containers cut short, and integers beyond 10^16, at any depth, in exponent form."""

    def __init__(self) -> None:
        super().__init__()
        self.maxlevel, self.maxlist, self.maxtuple, self.maxdict, self.maxstring, self.maxother = 3, 4, 4, 4, 40, 40

    def repr1(self, x: Any, level: int) -> str:
        # reprlib picks a method by the class's name; a class of one's own named "int" would get
        # the int method, so only the builtins (and reprlib's own modules') are picked by name
        if type(x).__module__ not in ("builtins", "collections", "array"):
            return self.repr_instance(x, level)
        return super().repr1(x, level)

    def repr_int(self, x: int, level: int) -> str:
        return _huge(x) if abs(x) >= 10**16 else repr(x)


class _JsonShort(_Short):
    def repr_str(self, x: str, level: int) -> str:
        text = str.__str__(x)
        return json.dumps(text) if len(text) <= self.maxstring else json.dumps(text[:self.maxstring - 3]) + "..."

    def repr_bool(self, x: bool, level: int) -> str:
        return "true" if x else "false"

    def repr_NoneType(self, x: None, level: int) -> str:  # noqa: N802 - reprlib's name for None
        return "null"


def finite(value: Any) -> float | None:
    """`value` as a finite float, or None if it is not a real number (bools are not) or too big.
    The float it converts to is what is judged and returned: a subclass whose `__float__`
    says something else (NaN, or a number out of range) is judged by that, and one whose
    `__float__` raises is None."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return None
    try:
        number = float(value)
    except Exception:  # noqa: BLE001 - OverflowError, or whatever a subclass's __float__ raises
        return None
    return number if type(number) is float and math.isfinite(number) else None


def plus_infinity(value: Any) -> bool:
    """Whether `value` is a real number (not a bool) that is +inf as a float."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return False
    try:
        return float(value) == math.inf
    except Exception:  # noqa: BLE001 - whatever a subclass's __float__ raises
        return False


def flag(value: Any) -> bool | None:
    """`value` as a bool if it is True or False (numpy's too), else None: a string such as
    "no", or 1, is not a switch."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    return None


def whole(value: Any) -> int | None:
    """`value` as an int if it is a whole number (an Integral, numpy's too; bools are not), else
    None. Its `__index__` gives the int that is judged and returned (an int subclass's `__int__`
    or `__float__` is not asked), and one that raises is None."""
    if isinstance(value, bool) or not isinstance(value, Integral):
        return None
    try:
        return int.__index__(operator.index(value))
    except Exception:  # noqa: BLE001 - whatever a subclass's __index__ raises
        return None


def check_int(name: str, value: object, lo: int, hi: int) -> int:
    """`value` as an int in [lo, hi] (not a bool, not a float), or a `UvrpError` naming it."""
    number = whole(value)
    if number is None or not lo <= number <= hi:
        raise UvrpError(f"{name}: must be an integer in [{lo}, {hi}], got {shown(value)}")
    return number


def number_field(owner: Any, name: str, low: float = 0.0, high: float = math.inf, *, none: bool = False,
                 infinite: bool = False) -> None:
    """Checks the frozen dataclass `owner`'s field `name`: a number in [low, high] (None too if
    `none`, +inf too if `infinite`), stored as a float; else a `UvrpError` naming `Type.name`."""
    value = getattr(owner, name)
    if value is None and none:
        return
    number = math.inf if infinite and plus_infinity(value) else finite(value)
    if number is None or not low <= number <= high:
        span = f"in [{low:g}, {high:g}]" if math.isfinite(high) else f"of at least {low:g}"
        extra = (" or infinite" if infinite else "") + (" or None" if none else "")
        raise UvrpError(f"{type(owner).__name__}.{name}: must be a number {span}{extra}, got {shown(value)}")
    object.__setattr__(owner, name, number + 0.0)  # numpy's as a float, -0.0 as 0.0


def count_field(owner: Any, name: str, *, none: bool = False, high: int = MAX_COUNT) -> None:
    """`number_field` for a whole number in [0, high]."""
    value = getattr(owner, name)
    if value is None and none:
        return
    number = whole(value)
    if number is None or not 0 <= number <= high:
        raise UvrpError(f"{type(owner).__name__}.{name}: must be a whole number in [0, {high}]"
                        f"{' or None' if none else ''}, got {shown(value)}")
    object.__setattr__(owner, name, number)


def flag_field(owner: Any, name: str) -> None:
    """`number_field` for true or false."""
    value = flag(getattr(owner, name))
    if value is None:
        raise UvrpError(f"{type(owner).__name__}.{name}: must be true or false, got {shown(getattr(owner, name))}")
    object.__setattr__(owner, name, value)


def named_fields(cls):
    """Class decorator: `cls(...)` (and `dataclasses.replace`) called with a field `cls` has not,
    too many values, one twice or a required one missing raises a `UvrpError` naming it, where
    the dataclass's own `__init__` raises a bare TypeError. Costs nothing when the call is right."""
    init = cls.__init__
    signature = inspect.signature(init)
    names = [name for name in signature.parameters if name != "self"]

    @functools.wraps(init)
    def checked(self, *values, **changes):
        try:
            init(self, *values, **changes)
        except TypeError as e:
            try:
                signature.bind(self, *values, **changes)
            except TypeError as wrong:
                unknown = next((k for k in changes if k not in names), None)
                if unknown is not None:
                    raise UvrpError(f"{cls.__name__}: has no field {shown(unknown)} (its fields: "
                                    f"{', '.join(names)})") from None
                raise UvrpError(f"{cls.__name__}: {wrong}") from None
            raise e

    cls.__init__ = checked
    return cls
