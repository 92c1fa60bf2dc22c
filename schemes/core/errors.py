"""Errors raised by the subdivision core.

Every error names the problem and where it is, so a user can find it in
their mesh (for example ``TopologyError: edge (12, 40) has 3 faces``).
"""


class SubdivisionError(Exception):
    """Base class of every error the core raises on bad input."""


class TopologyError(SubdivisionError):
    """The connectivity cannot be subdivided (non-manifold, bad faces...)."""


class GeometryError(SubdivisionError):
    """Positions or attribute values are unusable (NaN, inf, wrong shape)."""


class BudgetError(SubdivisionError):
    """The request would produce more faces than the face budget allows."""


class OptionError(SubdivisionError):
    """An unknown scheme, option or out-of-range setting."""
