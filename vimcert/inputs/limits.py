"""The limits every loader enforces before it parses or expands anything.

One place for every ceiling, so that ``docs/cli-contract.md`` and the code cannot disagree.
Each limit is far above what a real input needs and far below what would exhaust memory
or time; a file or value beyond one is refused with one line naming the limit.
"""

from __future__ import annotations

__all__ = [
    "MAX_DOF",
    "MAX_INPUT_BYTES",
    "MAX_LOG_BYTES",
    "MAX_YAML_ALIASES",
    "MAX_YAML_DEPTH",
    "MAX_YAML_INT_CHARS",
    "MAX_YAML_NODES",
]

#: Largest gains or scenario file read (bytes). A gains file of a 64-DoF arm is ~100 kB.
MAX_INPUT_BYTES = 1 << 20

#: Largest number of YAML nodes in a document, counted after alias expansion, so that a
#: short file of nested anchors (an "alias bomb") is refused during composition.
MAX_YAML_NODES = 100_000

#: Longest integer scalar (characters). Python refuses to print an integer of more than
#: 4300 digits, so an error message naming ``0xfff...`` (5000 digits) would itself fail;
#: every integer vimcert reads (a seed, a count) has fewer than 20.
MAX_YAML_INT_CHARS = 100

#: Largest number of alias references (``*name``) in a document.
MAX_YAML_ALIASES = 1_000

#: Deepest nesting of YAML collections (a gains file nests 3 levels, a scenario 5).
MAX_YAML_DEPTH = 32

#: Largest matrix dimension accepted before the robot is known (degrees of freedom).
MAX_DOF = 64

#: Largest simulation run (bytes of log and intermediates, estimated before anything is
#: allocated); the paper's 6-DoF scenario (20 s at dt = 1e-4) needs about 1.4 GB.
MAX_LOG_BYTES = 3 << 29
