"""The Wilson interval of a success rate: known values, its bounds at none and all successes, bad input."""

import pytest

from fcbt.evaluation.binomial import wilson_interval


@pytest.mark.parametrize(
    ("successes", "episodes", "low", "high"),
    [(5, 10, 0.2366, 0.7634), (0, 10, 0.0, 0.2775), (10, 10, 0.7225, 1.0), (18, 20, 0.6990, 0.9721)],
)
def test_wilson_interval_matches_the_textbook_values(successes, episodes, low, high):
    interval = wilson_interval(successes, episodes)
    assert interval.low == pytest.approx(low, abs=1e-4) and interval.high == pytest.approx(high, abs=1e-4)
    assert interval.rate == successes / episodes


def test_a_wider_confidence_gives_a_wider_interval_and_no_episodes_say_nothing():
    narrow, wide = wilson_interval(7, 20, 0.8), wilson_interval(7, 20, 0.99)
    assert wide.low < narrow.low < 0.35 < narrow.high < wide.high
    empty = wilson_interval(0, 0)
    assert (empty.low, empty.high, empty.rate) == (0.0, 1.0, None)


def test_impossible_counts_are_refused():
    with pytest.raises(ValueError, match="within 0..episodes"):
        wilson_interval(3, 2)
    with pytest.raises(ValueError, match="confidence"):
        wilson_interval(1, 2, 1.0)
