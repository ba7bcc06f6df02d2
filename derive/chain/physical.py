"""What a URDF's numbers may be: physical inertias, and ranges that real arms stay within.

An inertia tensor ``I`` (kg m^2, about the centre of mass) is physical when its principal
moments ``l1 <= l2 <= l3`` are >= 0 and satisfy the triangle inequality ``l1 + l2 >= l3``
(each is the sum of two non-negative second moments of the mass distribution). A slender
rod about its axis has ``l1 = 0``: positive semidefinite, physical, accepted. Both tests
allow :data:`TOLERANCE` times the largest moment for the rounding of the file's digits.

The ranges (:data:`RANGES`) hold every robot of example-robot-data many times over; a
value outside them is almost surely a typo or a unit slip (g for kg, mm for m), and
``--force`` accepts it (it must still be finite).
"""
from __future__ import annotations

import numpy as np

__all__ = ["TOLERANCE", "RANGES", "inertia_problem", "out_of_range"]

#: Relative tolerance of the inertia tests (the file's digits are rounded).
TOLERANCE = 1e-6
#: Largest magnitude accepted without ``--force``: quantity -> (bound, unit).
RANGES = {
    "mass": (1e4, "kg"),
    "inertia": (1e4, "kg m^2"),
    "length": (100.0, "m"),
    "axis": (1e3, ""),
}
#: Shortest axis accepted without ``--force`` (its length; a URDF writes a unit vector).
SHORTEST_AXIS = 1e-3


def inertia_problem(I: np.ndarray) -> str | None:
    """Why the symmetric ``I`` is not a physical inertia, or None (see the module)."""
    scale = float(np.max(np.abs(I)))
    if scale == 0:
        return None  # a point mass
    moments = np.linalg.eigvalsh(I / scale) * scale  # scaled: no overflow for any finite I
    tol = TOLERANCE * float(np.max(np.abs(moments)))
    listed = ", ".join(f"{v:.6g}" for v in moments)
    if moments[0] < -tol:
        return f"a negative principal moment (principal moments {listed} kg m^2)"
    if moments[0] + moments[1] < moments[2] - tol:
        return (f"principal moments {listed} kg m^2 that break the triangle inequality "
                "(the two smaller must add up to at least the largest)")
    return None


def out_of_range(quantity: str, values) -> str | None:
    """Why ``values`` (a number or array) are beyond :data:`RANGES` for ``quantity``, or None."""
    bound, unit = RANGES[quantity]
    largest = float(np.max(np.abs(values)))
    if quantity == "axis":
        length = float(np.linalg.norm(values)) if largest <= bound else largest
        if not SHORTEST_AXIS <= length <= bound:
            return (f"its length is {length:.3g}, not near 1 (accepted from {SHORTEST_AXIS:g} to "
                    f"{bound:g}; --force takes any)")
        return None
    if largest > bound:
        return (f"{largest:.6g} {unit} is beyond the {bound:g} {unit} of any real arm (a typo or "
                "a unit slip?; --force takes it)")
    return None
