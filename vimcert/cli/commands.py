"""The registered commands: name -> (module, attribute), imported only when used.

Lazy loading matters: the command modules pull in cvxpy, CasADi, Pinocchio and matplotlib,
and neither ``vimcert --help`` nor ``vimcert derive`` should pay for all of them at
start-up. :data:`SUMMARIES` holds each command's one-line summary for ``vimcert --help``,
so listing the commands imports none of them (a test keeps each summary equal to the first
line of its command's docstring).

Examples
--------
>>> COMMANDS["verify"]
('vimcert.cli.verify_cmd', 'verify')
>>> import importlib
>>> all(callable(getattr(importlib.import_module(m), a)) for m, a in COMMANDS.values())
True
"""

from __future__ import annotations

__all__ = ["COMMANDS", "SUMMARIES"]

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
    "list": ("vimcert.cli.list_cmd", "list_names"),
}

#: command -> the first line of its docstring (``vimcert --help`` prints it whole).
SUMMARIES: dict[str, str] = {
    "derive": "Audit DERIVATION (park-choi-2020, corrected-iss, PATH.py or a saved PATH.json).",
    "replay": "Re-check the evidence records of a derive run against its saved derivation.",
    "bounds": "Certified sandwiches of c_H, zeta and the eigenvalues of H over the joint box.",
    "design": "Synthesise minimal gains that a condition certifies over the workspace.",
    "verify": "Re-check a gains file over its workspace; exit 1 if a certificate fails.",
    "simulate": "Simulate a scenario and check the stability conditions along the run.",
    "refute": "Search THEOREM's hypotheses (e.g. park-choi-2020/theorem-2) for a diverging system.",
    "report": "Write the audit report as HTML and PDF.",
    "bench": "Print performance figures, each measured against its peer in the same run.",
    "export": "Write GAINS's gains and the certificate's assumptions for a controller.",
    "list": "List every name a command accepts: robots, scenarios, derivations, conditions.",
}
