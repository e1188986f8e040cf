"""bounds/bnb/dispatch: jobs reach the workers highest priority first, dropped ones never run.

The oracle is a recording actor behind a gate: jobs queued while its one worker is busy
must then run in (priority, submission) order, a job of a dropped round must not run at
all, and a round given a higher priority while queued must overtake. The false variant is
the submission order, which the recorded order must differ from.
"""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
import pytest

from vimcert.bounds.bnb.dispatch import ChunkRunner, Dispatcher
from vimcert.bounds.bnb.executor import Cancelled, Done


class _Gate:
    """A fake actor: records the order of its calls; the first call waits for the gate."""

    def __init__(self) -> None:
        self.order: list[Any] = []
        self.gate = threading.Event()
        self.runner = ChunkRunner()

    def load(self, key: int, task: Any) -> Done:
        return Done(self.runner.load(key, task))

    def run(self, key: int, chunks: Any) -> Done:
        self.gate.wait(10.0)
        self.order.append(chunks[0][0][0, 0])
        return Done(self.runner.run(key, chunks))

    def call(self, key: int, fn: Any, args: Any) -> Done:
        self.order.append(("call", args))
        return Done(self.runner.call(key, fn, args))


def _task(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return lo[:, 0], hi - lo, hi[:, 0]


def _chunks(tag: float) -> list[tuple[np.ndarray, np.ndarray]]:
    return [(np.full((1, 1), tag), np.full((1, 1), tag + 1.0))]


def test_queue_order_priority_and_drop() -> None:
    actor = _Gate()
    disp = Dispatcher([Done(actor)], Cancelled)
    try:
        first = disp.put(0, 1, _task, "run", _chunks(0.0))  # taken at once, waits at the gate
        while not _idle(disp):
            pass
        needed = threading.Event()
        dropped = threading.Event()
        jobs = {
            "a": disp.put(0, 1, _task, "run", _chunks(1.0)),
            "b": disp.put(1, 1, _task, "run", _chunks(2.0)),
            "c": disp.put(0, 1, _task, "run", _chunks(3.0), dropped),
            "d": disp.put(0, 1, _task, "run", _chunks(4.0), needed),
        }
        disp.drop(dropped)
        disp.raise_priority(needed, 2)  # "d"'s round is now the one waited for
        actor.gate.set()
        assert first.result(10.0)[0][2].tolist() == [1.0]
        for name in ("a", "b", "d"):
            jobs[name].result(10.0)
        with pytest.raises(Cancelled):
            jobs["c"].result(10.0)
    finally:
        disp.close()
    assert actor.order == [0.0, 4.0, 2.0, 1.0]
    assert actor.order != [0.0, 1.0, 2.0, 4.0]  # the false variant: submission order


def _idle(disp: Dispatcher) -> bool:
    """Whether the dispatcher's queue is empty (its one job taken by the actor's thread)."""
    with disp._cv:
        return not disp._jobs


def test_calls_go_first_and_closed_queue_cancels() -> None:
    actor = _Gate()
    actor.gate.set()
    disp = Dispatcher([Done(actor)], Cancelled)
    out = disp.put(2, 7, _task, "call", (lambda task, x: x * 2, (21,)))
    assert out.result(10.0) == 42
    disp.close()
    with pytest.raises(Cancelled):
        disp.put(0, 7, _task, "run", _chunks(0.0))


def test_a_dropped_round_in_flight_is_not_waited_for() -> None:
    actor = _Gate()
    disp = Dispatcher([Done(actor)], Cancelled)
    try:
        flag = threading.Event()
        busy = disp.put(0, 1, _task, "run", _chunks(0.0), flag)  # in flight, at the gate
        while not _idle(disp):
            pass
        after = disp.put(0, 1, _task, "run", _chunks(1.0))
        disp.drop(flag)
        with pytest.raises(Cancelled):
            busy.result(1.0)  # at once, although its call has not returned
        actor.gate.set()
        assert after.result(10.0)[0][2].tolist() == [2.0]  # the worker goes on
    finally:
        disp.close()
