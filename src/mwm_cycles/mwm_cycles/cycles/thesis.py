"""The thesis' own results (chapter 6): Table 6.1 (Mode A) and Table 6.2 (Mode B).

Fuel consumption in litres and range (cycle) time in seconds, per drive mode, verbatim. The
relative rows of the tables (optimal vs normal, %) follow from these by :func:`relative`; the
printed ones are kept as well (``printed_relative``): every printed value agrees with the
recomputed one to the printed digit.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ThesisRef:
    """A row of one of the thesis' tables, as a scenario names it (``thesis:``)."""

    table: str
    row: str


@dataclass(frozen=True)
class ThesisResult:
    fuel_l: float
    time_s: float


@dataclass(frozen=True)
class ThesisRow(ThesisRef):
    label: str  # the row's first column as the thesis prints it
    normal: ThesisResult
    optimal: ThesisResult
    printed_relative: tuple[float, float]  # the thesis' printed (fuel %, time %)


TABLE_6_1_TITLE = "Table 6.1: Normal and optimal control algorithm comparison - Mode A"
TABLE_6_2_TITLE = "Table 6.2: Normal and optimal control algorithm comparison - Mode B"

# fmt: off
ROWS: tuple[ThesisRow, ...] = (
    ThesisRow("6.1", "1500", "1500", ThesisResult(0.1610, 280.5), ThesisResult(0.1874, 398.0),
              (16.4, 41.9)),
    ThesisRow("6.1", "1800", "1800", ThesisResult(0.1322, 150.3), ThesisResult(0.1141, 110.6),
              (-13.7, -26.4)),
    ThesisRow("6.1", "2000", "2000", ThesisResult(0.1216, 98.4), ThesisResult(0.1150, 77.1),
              (-5.4, -21.6)),
    ThesisRow("6.1", "2200", "2200", ThesisResult(0.1246, 61.6), ThesisResult(0.1083, 51.5),
              (-13.1, -16.4)),
    ThesisRow("6.2", "mode_b", "2000 N (13m-15m), 500 kg (15m-45m)",
              ThesisResult(0.0356, 70.0), ThesisResult(0.0276, 62.0), (-22.5, -11.4)),
)
# fmt: on


def lookup(ref: ThesisRef | None) -> ThesisRow | None:
    """The row a reference names, or None."""
    if ref is None:
        return None
    for r in ROWS:
        if r.table == str(ref.table) and r.row == str(ref.row):
            return r
    return None


def relative(optimal: float, normal: float) -> float:
    """Optimal vs normal in % (the tables' last block): 100 (optimal - normal) / normal."""
    return 100.0 * (optimal - normal) / normal if normal else float("nan")
