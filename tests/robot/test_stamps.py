"""Tests of choose_times: which clock times a bag's samples, and why."""

import re

import numpy as np
import pytest

from sklearn_qann.robot._stamps import choose_times

N = 200
S = 10**9


def clean():
    """Stamps every 20 ms from 47.6 s; receive times 1-9 ms later."""
    rng = np.random.default_rng(0)
    header = (47.6 * S + np.arange(N) * 0.02 * S).astype(np.int64)
    receive = header + rng.integers(10**6, 9 * 10**6, N)
    values = np.column_stack([np.arange(N) * 0.01, np.zeros(N)])
    return header, receive, values


def test_clean_stamps_are_the_clock():
    header, receive, values = clean()
    choice = choose_times(header, receive, values)
    assert choice.clock == "header" and choice.reason == "header stamps"
    np.testing.assert_array_equal(choice.ns, header)
    np.testing.assert_array_equal(choice.rows, np.arange(N))
    assert choice.notes == ()


@pytest.mark.parametrize(
    ("edit", "reason"),
    [
        # A sim clock not yet running: the first stamps are zero.
        (lambda h: h.__setitem__(slice(0, 3), 0), r"3 of 200 header stamps are zero"),
        # One zero stamp at the start (once a 47.6 s gap).
        (lambda h: h.__setitem__(0, 0), r"1 of 200 header stamps are zero"),
        (lambda h: h.__setitem__(slice(None), h // S * S), r"coarse: .*whole seconds"),
        (
            lambda h: h.__setitem__(7, h[6]),
            r"1 header stamp\(s\) repeat with a different",
        ),
        (lambda h: h.__setitem__(slice(None), h[::-1].copy()), r"header times go back"),
    ],
)
def test_unusable_stamps_fall_back_to_receive_times(edit, reason):
    header, receive, values = clean()
    edit(header)
    choice = choose_times(header, receive, values)
    assert choice.clock == "receive"
    assert choice.reason.startswith("receive times: ")
    assert re.search(reason, choice.reason), choice.reason
    np.testing.assert_array_equal(choice.ns, receive)
    # Every sample kept: no gap where the zero stamp was.
    assert np.diff(choice.ns).max() < 0.05 * S


def test_swapped_stamps_are_sorted_and_exact_duplicates_dropped():
    header, receive, values = clean()
    header[[10, 11]] = header[[11, 10]]
    values[[10, 11]] = values[[11, 10]]
    header = np.insert(header, 50, header[50])  # a message recorded twice
    receive = np.insert(receive, 50, receive[50])
    values = np.insert(values, 50, values[50], axis=0)
    choice = choose_times(header, receive, values)
    assert choice.clock == "header"
    assert np.all(np.diff(choice.ns) > 0) and choice.ns.size == N
    assert choice.rows[10:12].tolist() == [11, 10]
    assert 51 not in choice.rows.tolist()
    assert choice.notes == (
        "1 sample(s) out of header-time order (after message(s) 10): sorted",
        "1 exact duplicate sample(s) dropped (message(s) 51)",
    )


def test_receive_bursts_keep_their_last_sample():
    header, receive, values = clean()
    header[:] = 0  # a driver that never stamps
    receive[[20, 40, 41]] = receive[[21, 42, 42]]  # bursts of 2 and 3
    choice = choose_times(header, receive, values)
    assert choice.clock == "receive"
    assert choice.reason.startswith("receive times: 200 of 200 header stamps are zero")
    assert [r for r in (20, 21, 40, 41, 42) if r in choice.rows] == [21, 42]
    assert choice.notes == (
        "3 sample(s) received in a burst with a later one dropped (message(s) "
        "20, 40, 41): their receive time is late",
    )


def test_a_clock_asked_for_is_used_or_refused_naming_the_messages():
    header, receive, values = clean()
    choice = choose_times(header, receive, values, time="receive")
    assert (choice.clock, choice.reason) == ("receive", "receive times, as asked")
    header[7] = header[6]
    with pytest.raises(
        ValueError,
        match=r"time='header': 1 header stamp\(s\) repeat with a different pose "
        r"\(messages 6 and 7\); try time='receive' or 'auto'\.",
    ):
        choose_times(header, receive, values, time="header")
    header[:2] = 0
    with pytest.raises(
        ValueError, match=r"time='header': 2 of 200 header stamps are zero"
    ):
        choose_times(header, receive, values, time="header")
    # Coarse stamps chosen by the user: their repeats are conflicts.
    header, receive, values = clean()
    with pytest.raises(ValueError, match=r"repeat with a different pose"):
        choose_times(header // S * S, receive, values, time="header")


def test_no_usable_clock_names_both_problems():
    header, receive, values = clean()
    header[:] = 0
    receive[:] = receive[::-1].copy()  # a recorder's clock running backwards
    with pytest.raises(
        ValueError,
        match=r"no usable time: 200 of 200 header stamps are zero .*, and receive "
        r"times go back at 199 of 199 steps",
    ):
        choose_times(header, receive, values)


def test_bad_time_option():
    header, receive, values = clean()
    with pytest.raises(
        ValueError, match=r"time must be one of 'auto', 'header', 'receive'; got 'gps'"
    ):
        choose_times(header, receive, values, time="gps")


def test_a_clock_that_starts_at_zero_is_no_unset_stamp():
    header, receive, values = clean()
    header -= header[0]  # a run logged from t = 0, as write_log writes it
    choice = choose_times(header, receive, values)
    assert choice.clock == "header" and choice.ns[0] == 0
