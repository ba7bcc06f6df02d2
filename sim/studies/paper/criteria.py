"""How a claim is judged: printed figures and their tolerance, checked items, verdicts.

A claim is checked item by item (one case, link or quantity each). An item
*holds*, *fails*, or is *undetermined* with a reason (a run diverged, a time is
undefined within the horizon, the steady-state error of an LQRT run that has not
settled, tracking that is not comparable). The claim's verdict follows from its items:

- ``reproduced``: every item holds, each outside the printed tolerance;
- ``partly reproduced``: some items hold and some fail, or every item holds but some only
  inside the printed tolerance (the tolerance decides it, and the reason says so);
- ``not reproduced``: some fail and none holds;
- ``not evaluable``: none fails, and some are undetermined (the reasons are given).

"Approximately X" and "almost X" are met by the values that round to X at the
precision the paper prints X with, i.e. X +- half a unit of its last significant
digit (:func:`printed_tolerance`): "90" (to the nearest 10) +- 5, "31" +- 0.5,
"3.6" +- 0.05. An item met only inside that tolerance says so (``inside_tolerance``), and a
claim that holds only through such items is partly reproduced, not reproduced: "approximately
90 %" printed to the nearest 10 would otherwise credit 85 % as 90 %.

Energy is compared only where the controllers track comparably
(:func:`energy_lower`): energy saved by not tracking is no saving.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Literal

import numpy as np

__all__ = ["Status", "Verdict", "VERDICTS", "Item", "Figure", "printed_tolerance", "at_least",
           "at_most", "within", "undetermined", "all_of", "verdict", "TRACKING_TOLERANCE",
           "tracks_no_worse", "energy_lower"]

Status = Literal["holds", "fails", "undetermined"]
Verdict = Literal["reproduced", "partly reproduced", "not reproduced", "not evaluable"]
VERDICTS: tuple[str, ...] = ("reproduced", "partly reproduced", "not reproduced", "not evaluable")

#: "Almost similar" tracking (%): each link's MSE within 10 % of the other controller's.
TRACKING_TOLERANCE = 10.0


def _meets(margin: float, scale: float) -> bool:
    """``margin >= 0`` up to float rounding (1e-9 relative), so that a value on a printed
    boundary (85 % against "approximately 90 %") is on the holding side."""
    return margin >= -1e-9 * max(1.0, abs(scale))


def printed_tolerance(text: str) -> float:
    """Half a unit of the last significant digit of a number as printed.

    Trailing zeros of an integer are not significant ("90" is given to the nearest 10).

    >>> [printed_tolerance(t) for t in ("90", "31", "5", "3.6", "0.4")]
    [5.0, 0.5, 0.5, 0.05, 0.05]
    """
    digits = text.strip().lstrip("+-")
    if "." in digits:
        return 0.5 * 10.0 ** -len(digits.split(".")[1])
    significant = digits.rstrip("0")
    return 0.5 * 10.0 ** (len(digits) - len(significant) if significant else 0)


@dataclass(frozen=True)
class Figure:
    """A figure as the paper prints it (``text``, e.g. "90"), in ``unit``."""

    text: str
    unit: str = "%"

    @property
    def value(self) -> float:
        return float(self.text)

    @property
    def tolerance(self) -> float:
        """:func:`printed_tolerance` of :attr:`text`."""
        return printed_tolerance(self.text)

    @property
    def low(self) -> float:
        return self.value - self.tolerance

    @property
    def high(self) -> float:
        return self.value + self.tolerance

    def __str__(self) -> str:
        """``"90 % +- 5 (printed to the nearest 10)"``."""
        return (f"{self.text} {self.unit} +- {self.tolerance:g} (printed to the nearest "
                f"{2 * self.tolerance:g})")


@dataclass(frozen=True)
class Item:
    """One checked statement of a claim.

    Attributes
    ----------
    label : str
        What is checked, e.g. ``"II/link1"`` or ``"link1 settling_time"``.
    value : float or None
        The number the test is applied to, in the claim's unit; None if there is none.
    status : {"holds", "fails", "undetermined"}
    margin : float or None
        Signed distance from the threshold, > 0 on the side where the item holds.
    bound : {"", ">=", "<="}
        Whether ``value`` is only a bound on the true value (e.g. censored at the horizon).
    note : str
        Why it is undetermined, or what qualifies it (e.g. met within the tolerance only).
    inside_tolerance : bool
        It holds only inside the printed figure's tolerance (short of the figure itself).
    """

    label: str
    value: float | None
    status: Status
    margin: float | None = None
    bound: str = ""
    note: str = ""
    inside_tolerance: bool = False

    def as_dict(self) -> dict:
        """Its fields; ``inside_tolerance`` only when set (results.json as before otherwise)."""
        record = asdict(self)
        if not self.inside_tolerance:
            del record["inside_tolerance"]
        return record


def undetermined(label: str, note: str, value: float | None = None, bound: str = "") -> Item:
    return Item(label, value, "undetermined", bound=bound, note=note)


def _inside_tolerance(value: float, nominal: float | None, holds_above: bool) -> str:
    if nominal is None:
        return ""
    short = value < nominal if holds_above else value > nominal
    return f"met only within the tolerance (printed {nominal:g})" if short else ""


def at_least(label: str, value: float | None, threshold: float, *, nominal: float | None = None,
             lower_bound: bool = False, note: str = "") -> Item:
    """``value >= threshold``. With ``lower_bound`` the true value is ``>= value``: the item
    then holds if the bound does, and is undetermined otherwise."""
    if value is None:
        return undetermined(label, note or "no value")
    margin = value - threshold
    if _meets(margin, threshold):
        qualifier = _inside_tolerance(value, nominal, holds_above=True)
        return Item(label, value, "holds", margin, ">=" if lower_bound else "",
                    "; ".join(t for t in (note, qualifier) if t), inside_tolerance=bool(qualifier))
    if lower_bound:
        return undetermined(label, note, value, ">=")
    return Item(label, value, "fails", margin, note=note)


def at_most(label: str, value: float | None, threshold: float, *, note: str = "") -> Item:
    """``value <= threshold``."""
    if value is None:
        return undetermined(label, note or "no value")
    margin = threshold - value
    return Item(label, value, "holds" if _meets(margin, threshold) else "fails", margin, note=note)


def within(label: str, value: float | None, low: Figure, high: Figure | None = None, *,
           note: str = "") -> Item:
    """``low.low <= value <= high.high``: "approximately low" (``high`` None) or "approximately
    low to high"; a value in the range only through the tolerance says so."""
    is_range, high = high is not None, high or low
    if value is None:
        return undetermined(label, note or "no value")
    margin = min(value - low.low, high.high - value)
    ok = _meets(margin, high.high)
    qualifier = ""
    if is_range and ok and not low.value <= value <= high.value:
        qualifier = "met only within the tolerance of the printed range"
    return Item(label, value, "holds" if ok else "fails", margin,
                note="; ".join(t for t in (note, qualifier) if t), inside_tolerance=bool(qualifier))


def all_of(label: str, items: list[Item], value: float | None = None) -> Item:
    """One item that holds if all of ``items`` hold, fails if any fails, else undetermined."""
    statuses = {i.status for i in items}
    notes = "; ".join(f"{i.label}: {i.note}" if i.note else i.label + f": {i.status}" for i in items)
    status = "fails" if "fails" in statuses else "holds" if statuses == {"holds"} else "undetermined"
    return Item(label, value, status, note=notes)


def verdict(items: list[Item]) -> tuple[Verdict, str]:
    """The claim's verdict from its items (module docstring), and the reason when it is not
    evaluable (the undetermined items' notes) or when the printed tolerance decides it."""
    statuses = [i.status for i in items]
    held, failed = statuses.count("holds"), statuses.count("fails")
    if failed:
        return ("partly reproduced" if held else "not reproduced"), ""
    if held == len(items) and items:
        inside = [i.label for i in items if i.inside_tolerance]
        if inside:
            return "partly reproduced", (
                f"the printed tolerance decides it: {', '.join(inside)} hold only inside it, "
                "short of the printed figure; every other item holds outright")
        return "reproduced", ""
    open_items = [f"{i.label}: {i.note}" for i in items if i.status == "undetermined"]
    return "not evaluable", "; ".join(open_items) or "nothing to check"


def tracks_no_worse(mse_a, mse_b) -> bool:
    """Whether A tracks no worse than B: every link's ``MSE_A <= (1 + 10 %) MSE_B``
    (:data:`TRACKING_TOLERANCE`), both already raised to their resolution floor."""
    a, b = np.asarray(mse_a, dtype=float), np.asarray(mse_b, dtype=float)
    limit = (1 + TRACKING_TOLERANCE / 100) * b
    return all(_meets(lim - x, lim) for x, lim in zip(a.ravel(), limit.ravel()))


def energy_lower(label: str, energy_a: float, energy_b: float, mse_a, mse_b, names: tuple[str, str],
                 *, concedes_worse_tracking: bool = False) -> Item:
    """Does A use less energy than B, judged only where that is a fair comparison?

    ``value`` is A's saving ``100 (1 - E_A / E_B)`` in %. A saving holds when A tracks no
    worse than B (:func:`tracks_no_worse`), or when the claim itself concedes that A tracks
    worse (``concedes_worse_tracking``). No saving fails when B tracks no worse than A.
    Otherwise the controller that uses less energy tracks worse: the energies are not
    comparable and the item is undetermined.
    """
    a, b = names
    if energy_b > 0:
        saving = 100.0 * (1.0 - energy_a / energy_b)
    else:  # B uses no energy: A saves nothing, and is infinitely worse if it uses any
        saving = 0.0 if energy_a <= 0 else -math.inf
    ratio = ", ".join(f"{x / y:.3g}" for x, y in zip(np.ravel(mse_a), np.ravel(mse_b)))
    if saving > 0:
        if tracks_no_worse(mse_a, mse_b):
            return Item(label, saving, "holds", saving)
        if concedes_worse_tracking:
            return Item(label, saving, "holds", saving,
                        note=f"{a} tracks worse (MSE {a}/{b} per link {ratio}), conceded by the claim")
        return undetermined(label, f"{a}'s saving comes with worse tracking (MSE {a}/{b} per link "
                                   f"{ratio}): energy saved by not tracking", saving)
    if tracks_no_worse(mse_b, mse_a):
        return Item(label, saving, "fails", saving)
    return undetermined(label, f"{b} uses less energy but tracks worse (MSE {a}/{b} per link "
                               f"{ratio}): not comparable", saving)
