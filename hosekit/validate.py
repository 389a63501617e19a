"""Argument checks shared by every layer: each raises ``ValueError`` naming the argument and what
is allowed, and returns the value in its plain Python type.

This module imports nothing from hosekit, so the lowest layers (geometry, physics) use it too.
Public functions validate once, at the boundary; kernels trust their inputs.
"""

from __future__ import annotations

import math
import numbers


def _plain_number(value):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return None
    return float(value)


def number(name: str, value, low: float | None = None, high: float | None = None, *,
           low_open: bool = False, high_open: bool = False, unit: str = "") -> float:
    """``value`` as a ``float`` if it is a finite real number in the range, else ``ValueError``.

    ``low``/``high`` bound the range (``None``: unbounded), closed unless ``low_open`` /
    ``high_open``; ``unit`` (for example ``"m"``) is named in the message.
    """
    number_ = _plain_number(value)
    suffix = f" {unit}" if unit else ""
    if number_ is None or not math.isfinite(number_):
        raise ValueError(f"{name} must be a finite number{suffix}, got {value!r}")
    lo_ok = low is None or (number_ > low if low_open else number_ >= low)
    hi_ok = high is None or (number_ < high if high_open else number_ <= high)
    if not (lo_ok and hi_ok):
        left = "(" if low_open else "["
        right = ")" if high_open else "]"
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        raise ValueError(f"{name} must lie in {left}{lo}, {hi}{right}{suffix}, got {value!r}")
    return number_


def positive(name: str, value, unit: str = "", *, allow_inf: bool = False) -> float:
    """``value`` as a ``float`` if it is a finite number > 0 (or ``math.inf`` with
    ``allow_inf``: "no limit"), else ``ValueError``."""
    number_ = _plain_number(value)
    ok = number_ is not None and number_ > 0 and (math.isfinite(number_) or
                                                 (allow_inf and number_ == math.inf))
    if not ok:
        suffix = f" ({unit})" if unit else ""
        what = "a positive number or inf (no limit)" if allow_inf else "a positive finite number"
        raise ValueError(f"{name} must be {what}{suffix}, got {value!r}")
    return number_


def non_negative(name: str, value, unit: str = "") -> float:
    """``value`` as a ``float`` if it is a finite number >= 0, else ``ValueError``."""
    number_ = _plain_number(value)
    if number_ is None or not math.isfinite(number_) or number_ < 0:
        suffix = f" ({unit})" if unit else ""
        raise ValueError(f"{name} must be a finite number >= 0{suffix}, got {value!r}")
    return number_


def integer(name: str, value, minimum: int | None = None, maximum: int | None = None) -> int:
    """``value`` as an ``int`` if it is an integer (not a bool, not a float) in
    ``[minimum, maximum]``, else ``ValueError``."""
    ok = isinstance(value, numbers.Integral) and not isinstance(value, bool)
    ok = ok and (minimum is None or value >= minimum) and (maximum is None or value <= maximum)
    if not ok:
        if minimum is not None and maximum is not None:
            allowed = f"an integer in [{minimum}, {maximum}]"
        elif minimum is not None:
            allowed = f"an integer >= {minimum}"
        elif maximum is not None:
            allowed = f"an integer <= {maximum}"
        else:
            allowed = "an integer"
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


def choice(name: str, value, allowed):
    """``value`` if it is one of ``allowed``, else ``ValueError`` listing them."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)!r}, got {value!r}")
    return value
