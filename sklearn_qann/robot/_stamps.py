"""Which clock a bag's samples are timed by, and the samples in its order.

A pose message has two times: its header stamp (when the pose was
measured) and the bag's receive time (when the recorder got it).  The
stamp is the right one when it is usable; real recordings have stamps that
are zero (a sim clock not yet running, a driver that never sets them),
coarse (whole seconds), or that jump back, and receive times that repeat
(``rosbag record`` writes messages it got in one burst with one time).
:func:`choose_times` judges both and picks one; either way the choice and
its reason are returned for the user.
"""

from dataclasses import dataclass

import numpy as np

__all__ = ["TIME_OPTIONS", "TimeChoice", "choose_times"]

TIME_OPTIONS = ("auto", "header", "receive")
#: A clock is coarse when more than this share of its samples (and more than
#: two) repeat a time.
COARSE_SHARE = 0.05
#: Receive times are coarse when more than this share repeat (bursts of
#: fewer are dropped but their last sample).
BURST_SHARE = 0.5
#: A clock jumps back (is not usable) when more than this share of its steps
#: (and more than two) go back; fewer are swapped samples, sorted.
BACKWARD_SHARE = 0.01
_SHOW = 5  # rows named in a message


@dataclass(frozen=True)
class TimeChoice:
    """The chosen clock and the samples it keeps, in time order.

    Attributes
    ----------
    ns : ndarray of int64
        The kept samples' times (ns), strictly increasing.
    rows : ndarray of int
        The kept samples' message numbers, in time order.
    clock : {"header", "receive"}
    reason : str
        Why this clock (one sentence for the user).
    notes : tuple of str
        Samples sorted or dropped.
    """

    ns: np.ndarray
    rows: np.ndarray
    clock: str
    reason: str
    notes: tuple


class _Unusable(Exception):
    """A clock the samples cannot be timed by; the message says why."""


def _rows(rows):
    rows = [int(r) for r in rows]
    shown = ", ".join(map(str, rows[:_SHOW]))
    return shown + (f" and {len(rows) - _SHOW} more" if len(rows) > _SHOW else "")


def _order(ns, values, name, strict):
    """The samples timed by ``ns``: sorted, exact duplicates dropped.

    Header stamps that are zero or repeat with a different pose refuse the
    clock; receive times that repeat are a recorder's burst, of which the
    last sample is kept.  Unless ``strict`` (a clock the user chose), a
    coarse or jumping clock is refused too.
    """
    n = ns.size
    zeros = np.flatnonzero(ns == 0)
    if zeros.tolist() == [0] and n > 2:
        # A clock that starts at 0 (a run logged from t = 0) is no unset stamp.
        steps = np.diff(ns[1:])
        typical = np.median(steps[steps > 0]) if np.any(steps > 0) else 0
        zeros = zeros[: int(not 0 < ns[1] <= 10 * typical)]
    if zeros.size and name == "header":
        raise _Unusable(
            f"{zeros.size} of {n} header stamps are zero (message(s) {_rows(zeros)})"
        )
    back = np.flatnonzero(np.diff(ns) < 0)
    if not strict and back.size > max(2, BACKWARD_SHARE * (n - 1)):
        raise _Unusable(
            f"{name} times go back at {back.size} of {n - 1} steps (first after "
            f"message {int(back[0])})"
        )
    order = np.argsort(ns, kind="stable")
    sorted_ns = ns[order]
    repeat = np.flatnonzero(np.diff(sorted_ns) == 0) + 1
    share = COARSE_SHARE if name == "header" else BURST_SHARE
    if not strict and repeat.size > max(2, share * n):
        whole = not np.any(ns % 10**9)
        raise _Unusable(
            f"{name} times are coarse: {repeat.size} of {n} repeat an earlier time"
            + (" (whole seconds only)" if whole else "")
        )
    same = np.all(values[order[repeat]] == values[order[repeat - 1]], axis=1)
    conflict = repeat[~same]
    keep = np.ones(n, dtype=bool)
    keep[repeat[same]] = False
    notes = []
    if conflict.size and name == "header":
        pairs = [f"{int(order[j - 1])} and {int(order[j])}" for j in conflict[:_SHOW]]
        raise _Unusable(
            f"{conflict.size} header stamp(s) repeat with a different pose "
            f"(messages {'; '.join(pairs)}"
            + (f" and {conflict.size - _SHOW} more" if conflict.size > _SHOW else "")
            + ")"
        )
    if conflict.size:
        # A recorder's burst: the messages it got at once.  The last came on
        # time; the earlier ones waited, so their receive times are late.
        late = conflict - 1
        keep[late] = False
        notes.append(
            f"{late.size} sample(s) received in a burst with a later one dropped "
            f"(message(s) {_rows(np.sort(order[late]))}): their receive time is late"
        )
    if back.size:
        notes.append(
            f"{back.size} sample(s) out of {name}-time order (after message(s) "
            f"{_rows(back)}): sorted"
        )
    if same.any():
        notes.append(
            f"{int(same.sum())} exact duplicate sample(s) dropped (message(s) "
            f"{_rows(np.sort(order[repeat[same]]))})"
        )
    return sorted_ns[keep], order[keep], tuple(notes)


def choose_times(header, receive, values, time="auto"):
    """Time a bag's samples by their header stamps or their receive times.

    Parameters
    ----------
    header, receive : ndarray of int64, shape (n,)
        Header stamps and receive times (ns), in message order.
    values : ndarray of shape (n, k)
        Each message's pose: samples with equal times and equal values are
        duplicates (dropped), with different values a conflict.
    time : {"auto", "header", "receive"}, default="auto"
        ``"auto"``: the header stamps unless they are zero, coarse, jump
        back or repeat with a different pose, then the receive times
        (if those are usable: of a burst of samples received at once, the
        last is kept).

    Returns
    -------
    choice : TimeChoice

    Raises
    ------
    ValueError
        One line: the chosen clock (or, for ``"auto"``, both) is unusable.

    Examples
    --------
    >>> import numpy as np
    >>> header = np.array([0, 0, 0], dtype=np.int64)
    >>> receive = np.array([5, 7, 6], dtype=np.int64) * 10**8
    >>> values = np.array([[0.0], [1.0], [2.0]])
    >>> choice = choose_times(header, receive, values)
    >>> choice.clock, choice.rows.tolist(), choice.notes[0][:14]
    ('receive', [0, 2, 1], '1 sample(s) ou')
    """
    if time not in TIME_OPTIONS:
        raise ValueError(
            f"time must be one of {', '.join(map(repr, TIME_OPTIONS))}; got {time!r}."
        )
    if time != "auto":
        try:
            ns, rows, notes = _order(
                header if time == "header" else receive, values, time, strict=True
            )
        except _Unusable as err:
            other = "receive" if time == "header" else "header"
            raise ValueError(
                f"time={time!r}: {err}; try time='{other}' or 'auto'."
            ) from None
        return TimeChoice(ns, rows, time, f"{time} times, as asked", notes)
    try:
        ns, rows, notes = _order(header, values, "header", strict=False)
        return TimeChoice(ns, rows, "header", "header stamps", notes)
    except _Unusable as err:
        problem = str(err)
    try:
        ns, rows, notes = _order(receive, values, "receive", strict=False)
    except _Unusable as err:
        raise ValueError(
            f"no usable time: {problem}, and {err}; the recording has no clock "
            "to time its samples by."
        ) from None
    return TimeChoice(ns, rows, "receive", f"receive times: {problem}", notes)
