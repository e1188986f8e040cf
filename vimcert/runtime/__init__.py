"""From certificate to controller: the run-time stiffness filter, the state monitor, export.

* :class:`SafeStiffness` (:mod:`.filter`): every control cycle, the requested K made
  symmetric, put inside the envelope and rate-limited so the certificate's hypotheses on
  K(t) hold (:mod:`.hypotheses` checks them; :mod:`.kernel` is the arithmetic, which the C
  filter of :mod:`.csource` repeats bit for bit);
* :class:`StateMonitor` (:mod:`.monitor`): whether a measured state is inside the region
  the certificate covers;
* :class:`EnergyTank` (:mod:`.tank`): the usual alternative, a passivity tank, as the peer;
* :func:`compare_filters` (:mod:`.compare`): both on the paper's Fig. 3 task and on a UR5
  task (imported on first use: it pulls in the simulator).
"""

from __future__ import annotations

from typing import Any

from vimcert.runtime.filter import SafeStiffness
from vimcert.runtime.hypotheses import hypotheses_hold, schedule_margins, stiffness_margins
from vimcert.runtime.monitor import StateMonitor
from vimcert.runtime.tank import EnergyTank

__all__ = [
    "EnergyTank",
    "SafeStiffness",
    "StateMonitor",
    "compare_filters",
    "hypotheses_hold",
    "schedule_margins",
    "stiffness_margins",
]


def __getattr__(name: str) -> Any:
    if name == "compare_filters":
        from vimcert.runtime.compare import compare_filters

        return compare_filters
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
