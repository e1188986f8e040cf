"""Dask speed-up of the workspace bounds: ``vimcert bounds`` serially and on 1 and 2 workers.

Each run is the command a user types, ``vimcert bounds --robot ur5 --max-boxes N --json``
(with ``--workers 1`` / ``--workers 2``), in a process of its own, so the wall time is the
user's: start-up, the cluster's start, the model, the four branch and bounds. The CPU
time is that of the process and everything it started and waited for (the workers). The
JSON documents must be identical but for their ``time_s`` fields (the box budget fixes
every number); a row whose results differ fails its target whatever its time.

Target (issue: Dask that scales): 2 workers at least 1.6 times faster than serial on an
idle 2-core machine; the load average is in the detail, since the figure means little
on a loaded one. With ``repeat`` the configurations alternate and the fastest run of each
is compared. The rows alone, for a quiet measurement::

    python -m vimcert.bench.bounds_dask --boxes 60000 --repeat 3
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from collections.abc import Sequence
from typing import Any

from vimcert.bench import Figure

__all__ = ["SPEED_UP_TARGET", "dask_figures", "main", "strip_times", "timed_bounds"]

#: Wall-time speed-up of 2 workers over serial the issue asks for.
SPEED_UP_TARGET = 1.6


def strip_times(doc: Any) -> Any:
    """``doc`` without its ``time_s`` fields, at any depth (the only fields that may differ).

    Examples
    --------
    >>> strip_times({"a": 1, "time_s": 2.0, "b": [{"time_s": 1, "c": 3}]})
    {'a': 1, 'b': [{'c': 3}]}
    """
    if isinstance(doc, dict):
        return {k: strip_times(v) for k, v in doc.items() if k != "time_s"}
    if isinstance(doc, list):
        return [strip_times(v) for v in doc]
    return doc


def timed_bounds(boxes: int, workers: int | None) -> tuple[float, float, Any]:
    """Wall seconds, CPU seconds and JSON document of one ``vimcert bounds`` process.

    Raises
    ------
    RuntimeError
        When the process fails (its stderr's last line is in the message).
    """
    args = [sys.executable, "-m", "vimcert", "bounds", "--robot", "ur5"]
    args += ["--max-boxes", str(boxes), "--budget", "1e6", "--json"]
    if workers is not None:
        args += ["--workers", str(workers)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=dict(os.environ), check=False)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if proc.returncode not in (0, 1):  # 1: not every quantity converged, a valid result
        last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"vimcert bounds failed ({proc.returncode}): {last}")
    return wall, cpu, json.loads(proc.stdout)


def _measure(
    boxes: int, workers: Sequence[int], repeat: int
) -> tuple[dict[int | None, list[tuple[float, float, float]]], dict[int | None, bool]]:
    """Each run ``repeat`` times, serial and the worker counts alternating (so a change of
    load hits them alike): ``{workers: [(wall, cpu, load)]}`` and whether every document
    equals the first serial one but for its ``time_s`` fields."""
    runs: dict[int | None, list[tuple[float, float, float]]] = {None: []}
    same: dict[int | None, bool] = {None: True}
    reference: Any = None
    for _ in range(max(int(repeat), 1)):
        for count in (None, *workers):
            load = os.getloadavg()[0]
            wall, cpu, doc = timed_bounds(boxes, count)
            if reference is None:
                reference = strip_times(doc)
            runs.setdefault(count, []).append((wall, cpu, load))
            same[count] = same.get(count, True) and strip_times(doc) == reference
    return runs, same


def dask_figures(boxes: int, repeat: int = 1, workers: Sequence[int] = (1, 2)) -> list[Figure]:
    """One figure per worker count: wall-time speed-up over serial, best run of each.

    Parameters
    ----------
    boxes
        The box budget of every run (the same numbers on any machine).
    repeat
        Runs of each configuration, alternating; the fastest of each is compared (the
        others were slowed by whatever else ran), every one's JSON checked.
    workers
        The worker counts to compare with serial.
    """
    runs, same = _measure(boxes, workers, repeat)
    wall_s, cpu_s, _ = min(runs[None])
    out = []
    for count in workers:
        wall, cpu, _ = min(runs[count])
        target = SPEED_UP_TARGET if count == 2 else None
        walls = ", ".join(f"{w:.1f}/{c:.1f}" for w, c, _ in runs[count])
        serial_walls = ", ".join(f"{w:.1f}/{c:.1f}" for w, c, _ in runs[None])
        loads = ", ".join(f"{ld:.1f}" for _, _, ld in runs[None] + runs[count])
        out.append(
            Figure(
                name=f"Dask, vimcert bounds --robot ur5 --max-boxes {boxes}, {count} worker"
                + ("s" if count > 1 else ""),
                value=wall_s / wall,
                unit="x",
                peer="serial, same box budget",
                peer_value=1.0,
                target=(
                    f">= {target:g}x serial wall time (idle 2-core machine), identical JSON"
                    if target is not None
                    else "identical JSON"
                ),
                meets_target=bool(same[count] and (target is None or wall_s / wall >= target)),
                detail=(
                    f"best wall {wall:.1f} s (serial {wall_s:.1f} s), CPU {cpu:.1f} s (serial "
                    f"{cpu_s:.1f} s); every run's wall/CPU s {walls} (serial {serial_walls}); JSON identical "
                    f"but for time_s: {same[count] and same[None]}; load average at the "
                    f"starts {loads}"
                ),
            )
        )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m vimcert.bench.bounds_dask [--boxes N] [--repeat R]``: the Dask rows alone.

    Prints one line per worker count; exit 0 when every figure meets its target.
    """
    parser = argparse.ArgumentParser(prog="python -m vimcert.bench.bounds_dask")
    parser.add_argument("--boxes", type=int, default=60000, help="box budget (default 60000)")
    parser.add_argument("--repeat", type=int, default=3, help="runs of each (default 3)")
    args = parser.parse_args(argv)
    figures = dask_figures(args.boxes, args.repeat)
    for fig in figures:
        verdict = "meets" if fig.meets_target else "misses"
        print(f"{fig.name}: {fig.value:.2f}{fig.unit} ({verdict} {fig.target}); {fig.detail}")
    return 0 if all(f.meets_target for f in figures) else 1


if __name__ == "__main__":
    sys.exit(main())
