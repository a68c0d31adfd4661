"""The benchmarks' timing helpers: what they call and return (no timing asserts)."""

import pytest

from experiments.timing import median_time, timed


def test_timed_returns_the_result_of_one_call():
    calls = []
    seconds, out = timed(lambda: calls.append(1) or "done")
    assert out == "done" and calls == [1] and seconds >= 0.0


@pytest.mark.parametrize("warm_up", [True, False])
def test_median_time_calls_repeats_plus_the_warm_up(warm_up):
    calls = []

    def fn():
        calls.append(len(calls))
        return len(calls)

    seconds, out = median_time(fn, 5, warm_up=warm_up)
    assert len(calls) == 5 + warm_up and seconds >= 0.0
    assert out == (1 if warm_up else 5)
    with pytest.raises(ValueError, match="repeats"):
        median_time(fn, 0)
