"""The registered commands: name -> (module, attribute), imported only when used.

Lazy loading matters: the command modules pull in cvxpy, CasADi, Pinocchio and matplotlib,
and ``vimcert derive`` should not pay for all of them at start-up.

Examples
--------
>>> COMMANDS["verify"]
('vimcert.cli.verify_cmd', 'verify')
>>> import importlib
>>> all(callable(getattr(importlib.import_module(m), a)) for m, a in COMMANDS.values())
True
"""

from __future__ import annotations

__all__ = ["COMMANDS"]

COMMANDS: dict[str, tuple[str, str]] = {
    "derive": ("vimcert.cli.derive_cmd", "derive"),
    "replay": ("vimcert.cli.replay_cmd", "replay"),
    "bounds": ("vimcert.cli.bounds_cmd", "bounds"),
    "design": ("vimcert.cli.design_cmd", "design"),
    "verify": ("vimcert.cli.verify_cmd", "verify"),
    "simulate": ("vimcert.cli.simulate_cmd", "simulate"),
    "refute": ("vimcert.cli.refute_cmd", "refute"),
    "report": ("vimcert.cli.report_cmd", "report"),
    "bench": ("vimcert.cli.bench_cmd", "bench"),
    "export": ("vimcert.cli.export_cmd", "export"),
}
