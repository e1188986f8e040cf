"""What a derivation module leaves running: code that could act during the audit.

The integrity tripwire (:mod:`vimcert.proof.integrity`) compares the kernel's code after
loading and after the audit. Code that runs *between* those checks escapes it: a thread a
derivation started, a signal handler with an interval timer, a trace or profile function,
a garbage-collector callback. Each can swap a kernel function for the audit and put the
original back before the second check (a thread doing so made ``x^T x = 2 x^T x``
verified, exit 0). :func:`hooks` records them before the module runs and
:func:`started` names the first one it added. Like the tripwire, this is not isolation.

Examples
--------
>>> before = hooks()
>>> started(before) is None
True
"""

from __future__ import annotations

import gc
import signal
import sys
import threading
from typing import Any

__all__ = ["hooks", "started"]

_TIMERS = tuple(
    getattr(signal, name)
    for name in ("ITIMER_REAL", "ITIMER_VIRTUAL", "ITIMER_PROF")
    if hasattr(signal, name)
)


def _handlers() -> dict[int, int]:
    out = {}
    for sig in signal.valid_signals():
        try:
            out[int(sig)] = id(signal.getsignal(sig))
        except (OSError, ValueError):  # not a signal Python can query
            continue
    return out


def hooks() -> dict[str, Any]:
    """Identities of the running threads and of every hook that runs code asynchronously."""
    return {
        "threads": {t.ident for t in threading.enumerate()},
        "signal handlers": _handlers(),
        "interval timers": [signal.getitimer(t) != (0.0, 0.0) for t in _TIMERS],
        "trace function": id(sys.gettrace()),
        "profile function": id(sys.getprofile()),
        "thread trace function": id(threading.gettrace()),
        "thread profile function": id(threading.getprofile()),
        "garbage-collector callbacks": [id(c) for c in gc.callbacks],
    }


def started(before: dict[str, Any]) -> str | None:
    """The first hook added since ``before`` (:func:`hooks`), in words, or None."""
    now = hooks()
    if now["threads"] - before["threads"]:
        return "a thread that is still running"
    for key in now:
        if key != "threads" and now[key] != before[key]:
            return f"a changed {key[:-1] if key.endswith('s') else key}"
    return None
