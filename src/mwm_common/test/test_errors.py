"""mwm_common.errors: the one-line user errors."""

import math

import pytest

from mwm_common.errors import UserError, check_choice, check_number, unknown_keys_message


def test_check_number_accepts_ints_and_range_edges() -> None:
    assert check_number("rate_hz", 100, 1.0, 1000.0) == 100.0
    assert check_number("x", 1.0, 1.0, 2.0) == 1.0


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf, "fast", True, None])
def test_check_number_rejects_with_key_and_range(value: object) -> None:
    with pytest.raises(UserError) as err:
        check_number("rate_hz", value, 1.0, 1000.0)
    text = str(err.value)
    assert text.startswith("rate_hz: ") and "[1, 1000]" in text and "\n" not in text


def test_check_choice_lists_allowed() -> None:
    assert check_choice("mode", "ecu", ("ecu", "mirror")) == "ecu"
    with pytest.raises(UserError, match=r"mode: 'ecu2' is not allowed \(allowed: ecu, mirror\)"):
        check_choice("mode", "ecu2", ("ecu", "mirror"))


def test_unknown_keys_suggest_the_closest() -> None:
    msg = unknown_keys_message("parameter", ["lockstp"], ["lockstep", "rate_hz"])
    assert msg == "unknown parameter 'lockstp' (did you mean 'lockstep'?)"
    msg = unknown_keys_message("key", ["zzz", "rate_h"], ["lockstep", "rate_hz"])
    assert msg == "unknown keys 'rate_h' (did you mean 'rate_hz'?), 'zzz'"
