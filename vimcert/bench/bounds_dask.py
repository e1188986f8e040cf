"""Dask speed-up of the workspace bounds: ``vimcert bounds`` serially and on 1 and 2 workers.

Each run is the command a user types, ``vimcert bounds --robot ur5 --max-boxes N --json``
(with ``--workers 1`` / ``--workers 2``), in a process of its own, so the wall time is the
user's: start-up, the cluster's start, the model, the four branch and bounds. The CPU
time is that of the process and everything it started and waited for (the workers). The
JSON documents must be identical but for their ``time_s`` fields (the box budget fixes
every number); a row whose results differ fails its target whatever its time.

Target (issue: Dask that scales): 2 workers at least 1.6 times faster than serial on an
idle 2-core machine; the load average is in the detail, since the figure means little
on a loaded one.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from typing import Any

from vimcert.bench import Figure

__all__ = ["SPEED_UP_TARGET", "dask_figures", "strip_times", "timed_bounds"]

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


def dask_figures(boxes: int) -> list[Figure]:
    """One figure per worker count (1 and 2): wall-time speed-up over serial.

    Parameters
    ----------
    boxes
        The box budget of every run (the same numbers on any machine).
    """
    wall_s, cpu_s, doc = timed_bounds(boxes, None)
    reference = strip_times(doc)
    out = []
    for workers in (1, 2):
        load = os.getloadavg()[0]
        wall, cpu, doc_w = timed_bounds(boxes, workers)
        same = strip_times(doc_w) == reference
        target = SPEED_UP_TARGET if workers == 2 else None
        out.append(
            Figure(
                name=f"Dask, vimcert bounds --robot ur5 --max-boxes {boxes}, {workers} worker"
                + ("s" if workers > 1 else ""),
                value=wall_s / wall,
                unit="x",
                peer="serial, same box budget",
                peer_value=1.0,
                target=(
                    f">= {target:g}x serial wall time (idle 2-core machine), identical JSON"
                    if target is not None
                    else "identical JSON"
                ),
                meets_target=bool(same and (target is None or wall_s / wall >= target)),
                detail=(
                    f"wall {wall:.1f} s (serial {wall_s:.1f} s), CPU {cpu:.1f} s (serial "
                    f"{cpu_s:.1f} s); JSON identical but for time_s: {same}; "
                    f"load average {load:.1f}"
                ),
            )
        )
    return out
