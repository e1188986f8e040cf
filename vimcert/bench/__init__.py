"""Performance figures, each measured against its peer in the same run.

Each area contributes a module here with a ``figures(quick: bool) -> list[Figure]``
function listed in :data:`AREAS`; ``vimcert bench`` runs them. Targets live here, never in
timed tests (docs/recipes/add-benchmark.md says how to add one).

Examples
--------
>>> from vimcert.bench import Figure
>>> fig = Figure("H+Hdot batch", 0.02, "s", peer="pinocchio", peer_value=0.04)
>>> fig.ratio
0.5
>>> Figure("audit park-choi-2020", 3.0, "s").ratio is None  # no peer, no ratio
True
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from dataclasses import dataclass

from vimcert.errors import InputError
from vimcert.progress import ProgressFn, report_progress

__all__ = ["AREAS", "Figure", "run_figures"]

#: Modules of :mod:`vimcert.bench` that provide ``figures(quick)``, in run order.
AREAS: tuple[str, ...] = (
    "proof",
    "dynamics",
    "bounds",
    "design",
    "simulate",
    "report",
    "runtime",
)


@dataclass(frozen=True)
class Figure:
    """One performance figure.

    Attributes
    ----------
    name
        What was measured.
    value
        vimcert's measurement.
    unit
        Unit of ``value`` and ``peer_value``.
    peer
        The peer it is compared with (empty when there is none).
    peer_value
        The peer's measurement, or None.
    target
        The target, as text (``"<= 2x pinocchio"``).
    meets_target
        Whether the target was met, or None when there is no target.
    detail
        Anything else worth reporting.
    """

    name: str
    value: float
    unit: str
    peer: str = ""
    peer_value: float | None = None
    target: str = ""
    meets_target: bool | None = None
    detail: str = ""

    @property
    def ratio(self) -> float | None:
        """vimcert's value over the peer's, when there is a peer."""
        if self.peer_value in (None, 0):
            return None
        return self.value / float(self.peer_value)  # type: ignore[arg-type]


def run_figures(
    areas: Iterable[str] | None = None, quick: bool = False, progress: ProgressFn | None = None
) -> list[Figure]:
    """Run the benchmark areas and collect their figures.

    Parameters
    ----------
    areas
        Subset of :data:`AREAS`; all when None.
    quick
        Smaller problem sizes, for a smoke run.
    progress
        Progress callback.

    Raises
    ------
    InputError
        An area that is not in :data:`AREAS`.

    Notes
    -----
    An area whose module is absent from this build is left out (the areas are developed in
    parallel); a module that exists but fails to import raises, so a missing dependency of a
    benchmark is never mistaken for a missing benchmark.

    Examples
    --------
    >>> run_figures([])
    []
    >>> run_figures(["speed"])
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: unknown bench area 'speed'; areas are: proof, dynamics, ...
    """
    chosen = list(areas) if areas is not None else list(AREAS)
    unknown = [a for a in chosen if a not in AREAS]
    if unknown:
        raise InputError(f"unknown bench area {unknown[0]!r}; areas are: {', '.join(AREAS)}")
    out: list[Figure] = []
    for i, area in enumerate(chosen):
        report_progress(progress, i, len(chosen), f"bench {area}")
        name = f"vimcert.bench.{area}"
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        out.extend(module.figures(quick))
    report_progress(progress, len(chosen), len(chosen), "bench done")
    return out
