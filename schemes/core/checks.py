"""Argument checks shared by every layer: whole numbers, index arrays, number arrays.

Each refuses with the error class its caller names (a ``SubdivisionError``),
naming the argument and the value, so that hostile input never reaches NumPy
as something it would truncate (0.7 -> 0), wrap (2**63 + 5 -> negative) or
fail on with its own exception.  Option checks (levels, budgets, booleans,
modes) are one layer up, in ``rules/options.py``.
"""

import math
import numbers

import numpy as np

from .errors import GeometryError, OptionError

INT64_MIN, INT64_MAX = -2 ** 63, 2 ** 63 - 1


def short(value, limit=60):
    """``repr(value)`` cut to ``limit`` characters, for messages; a NumPy
    scalar as its Python value (NumPy 2 prints ``np.float64(0.5)``)."""
    try:
        if isinstance(value, np.generic):
            value = value.item()
        text = repr(value)
    except Exception:            # a hostile __repr__
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[:limit - 3] + "..."


def count_text(count, separators=True, digits=21):
    """An integer for a message: exact (with separators) up to ``digits``
    digits, else '~1.00e+400' (``str`` of an int over 4,300 digits raises,
    ``float`` of one past 1e308 overflows)."""
    count = int(count)
    if abs(count) < 10 ** digits:
        return f"{count:,}" if separators else str(count)
    exponent = math.log10(abs(count))
    mantissa = 10 ** (exponent - math.floor(exponent))
    return f"~{'-' if count < 0 else ''}{mantissa:.2f}e+{math.floor(exponent)}"


def index_text(index):
    """A vertex or face index for a message: exact up to 60 digits."""
    return count_text(index, separators=False, digits=60)


def whole_number(value, name, error=OptionError):
    """``value`` as an int: a Python or NumPy integer, not a bool, a float or a string."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise error(f"{name} must be a whole number, got {short(value)}")
    return int(value)


def index_array(values, name, error=OptionError):
    """``values`` (any shape) as an int64 array of whole numbers.

    Integer arrays and lists pass; floats pass only where every value is a
    whole number (1.0, not 0.7 or NaN); booleans, strings and values outside
    int64 are refused, naming the first bad value."""
    try:
        array = np.asarray(values)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} must be whole numbers, got {short(values)}") from None
    kind = array.dtype.kind
    if kind == "i":
        return array.astype(np.int64, copy=False)
    if kind == "u":
        big = array > INT64_MAX
        if big.any():
            raise error(f"{name} has {array[big].flat[0]}, too large for an index")
        return array.astype(np.int64)
    if kind == "f" and array.size:
        bad = ~np.isfinite(array) | (array != np.round(array))
        bad |= (array < INT64_MIN) | (array >= 2.0 ** 63)
        if bad.any():
            raise error(f"{name} must be whole numbers, got {short(array[bad].flat[0])}")
        return array.astype(np.int64)
    if kind == "f" or (kind == "O" and array.size == 0):
        return array.astype(np.int64)
    if kind == "O":
        flat = array.reshape(-1)
        for value in flat:
            whole_number(value, name, error)
            if not INT64_MIN <= value <= INT64_MAX:
                raise error(f"{name} has {index_text(value)}, too large for an index")
        return flat.astype(np.int64).reshape(array.shape)
    raise error(f"{name} must be whole numbers, got {short(values)}")


def real_array(values, name, error=OptionError):
    """``values`` as a float64 array; ``error`` when they are not numbers."""
    if isinstance(values, (str, bytes)) or values is None:
        raise error(f"{name} must be numbers, got {short(values)}")
    try:
        array = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise error(f"{name} must be numbers, got {short(values)}") from None
    return array


def finite_rows(values, name, width=3, single=False, error=OptionError):
    """(n, width) finite float64 rows; ``single``: exactly one row of ``width``
    numbers, returned as (1, width)."""
    array = real_array(values, name, error)
    if not (array.shape == (width,) if single else
            (array.ndim == 2 and array.shape[1] == width)):
        want = f"{width} numbers" if single else f"an (n, {width}) array"
        raise error(f"{name} must be {want}, got shape {array.shape}")
    array = array.reshape(-1, width)
    bad = first_non_finite(array)
    if bad is not None:
        raise error(f"{name} must be finite, got {tuple(array[bad].tolist())}")
    return array


def huge_exponent(values, above=500):
    """e with max |values| < 2**e when that passes 2**``above``, else 0: scaling
    by 2**-e is exact and keeps squares and sums of such values from
    overflowing (coordinates near 1e308); below it nothing is scaled."""
    largest = float(np.abs(values).max(initial=0.0)) if np.size(values) else 0.0
    return int(np.frexp(largest)[1]) if largest > 2.0 ** above else 0


def check_finite_result(result, source):
    """``result`` when it is finite; a GeometryError saying that the finite
    ``source`` is too large (its weighted sums overflow float64) otherwise."""
    if np.isfinite(result).all():
        return result
    largest = float(np.abs(source).max()) if np.size(source) else 0.0
    raise GeometryError(f"the input's coordinates are too large to subdivide (largest "
                        f"magnitude {largest:.3g}): the weighted sums overflow float64; "
                        f"scale the mesh down")


def first_non_finite(array):
    """Index (into the first axis) of the first row with a NaN or infinity, or None."""
    if np.isfinite(array).all():             # the common case, without a per-row pass
        return None
    rows = np.asarray(array).reshape(len(array), -1)
    bad = np.flatnonzero(~np.isfinite(rows).all(axis=1))
    return int(bad[0]) if len(bad) else None


__all__ = ["count_text", "index_text", "whole_number", "index_array", "real_array",
           "finite_rows", "first_non_finite", "huge_exponent", "check_finite_result", "short",
           "INT64_MIN", "INT64_MAX"]
