"""The thesis' printed relative rows (optimal vs normal, %) follow from its absolute values."""

from __future__ import annotations

import pytest

from mwm_cycles.cycles.thesis import ROWS, relative


@pytest.mark.parametrize("row", ROWS, ids=lambda r: f"{r.table}-{r.row}")
def test_printed_relative_rows_agree_to_the_printed_digit(row) -> None:
    fuel = relative(row.optimal.fuel_l, row.normal.fuel_l)
    time = relative(row.optimal.time_s, row.normal.time_s)
    # the thesis prints one decimal: the recomputed value rounds to it (half a digit apart)
    assert abs(fuel - row.printed_relative[0]) <= 0.05 + 1e-9
    assert abs(time - row.printed_relative[1]) <= 0.05 + 1e-9


def test_mode_b_by_hand() -> None:
    # Table 6.2: 0.0276 l vs 0.0356 l -> -22.47 %; 62.0 s vs 70.0 s -> -11.43 %
    (b,) = [r for r in ROWS if r.row == "mode_b"]
    assert relative(b.optimal.fuel_l, b.normal.fuel_l) == pytest.approx(-22.472, abs=1e-3)
    assert relative(b.optimal.time_s, b.normal.time_s) == pytest.approx(-11.429, abs=1e-3)
