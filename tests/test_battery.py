"""The conformance battery can fail: every deliberately broken layout or engine change in
tests/broken_layouts.py is rejected, first by the check it names."""

from __future__ import annotations

import pytest

from stratbench.conformance import ALPHA, BATTERY_FALSE_ALARM, CHECKS, ConformanceError
from stratbench.testing import check_sampler

from broken_layouts import BROKEN


def test_the_battery_states_a_false_alarm_rate_of_at_most_1e_4():
    assert BATTERY_FALSE_ALARM <= 1e-4 and sum(ALPHA.values()) <= BATTERY_FALSE_ALARM
    assert set(ALPHA) <= set(CHECKS)


@pytest.mark.parametrize("broken", BROKEN, ids=[b.name for b in BROKEN])
def test_the_suite_rejects_every_broken_layout(broken):
    layout = broken.layout()
    with broken.patch():
        with pytest.raises(ConformanceError) as err:
            check_sampler(layout)
    assert err.value.check == broken.catches, str(err.value)
    assert type(layout).__name__ in str(err.value)
