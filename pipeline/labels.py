# SPDX-License-Identifier: GPL-3.0-or-later
"""What the user reads for a scheme name: "catmull_clark" -> "Catmull-Clark"."""

# Names whose label is not just the title-cased name.
_SCHEME_LABELS = {
    "catmull_clark": "Catmull-Clark",
    "doo_sabin": "Doo-Sabin",
    "mid_edge": "Mid-Edge",
    "sqrt3": "\u221a3",
    "sqrt3_interpolating": "Interpolatory \u221a3",
}
_CURVE_SCHEME_LABELS = {
    "linear": "Linear",
    "chaikin": "Chaikin",
    "cubic_bspline": "Cubic B-Spline",
    "four_point": "4-Point",
}


def _label(name, special):
    return special.get(name, name.replace("_", " ").title())


def scheme_label(name: str) -> str:
    """Label of a surface scheme (``schemes.SCHEMES``)."""
    return _label(name, _SCHEME_LABELS)


def curve_scheme_label(name: str) -> str:
    """Label of a curve scheme (``schemes.CURVE_SCHEMES``)."""
    return _label(name, _CURVE_SCHEME_LABELS)
