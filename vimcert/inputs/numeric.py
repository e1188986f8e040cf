"""Numbers from documents and flags: real numbers only, finite, and inside a stated range.

A :class:`Range` is one rule (bounds, open or closed ends, integer or real). Every numeric
value a user gives, in a file or a flag, is checked against one of the named ranges below,
so that the same kind of quantity obeys the same rule everywhere; ``docs/cli-contract.md``
lists them.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Any

from vimcert.errors import InputError

__all__ = [
    "ALPHA",
    "BOXES",
    "BUDGET_S",
    "COUNT",
    "DAMPING",
    "DAMPING_FLOOR",
    "DISTURBANCE",
    "DURATION_S",
    "EPS",
    "ERROR_RADIUS",
    "GAIN_EIGENVALUE",
    "GROWTH",
    "ISS_GAIN",
    "ITERATIONS",
    "JOINT_POSITION",
    "JOINT_SPEED",
    "MARGIN",
    "MAX_ENTRY",
    "PROBES",
    "PROBE_BOXES",
    "RATE",
    "REAL",
    "SAMPLES",
    "SEED",
    "SOLVES",
    "STIFFNESS",
    "TIME_S",
    "TOLERANCE",
    "WEIGHT",
    "WORKERS",
    "Range",
    "check_number",
    "parse_number",
    "parse_real",
]


@dataclass(frozen=True)
class Range:
    """An interval of admissible values, with open or closed ends.

    Attributes
    ----------
    lo, hi
        The ends (finite, or +-inf for a one-sided rule; the value itself must be finite).
    lo_open, hi_open
        Whether the ends are excluded.
    integer
        Whether only integers are admissible.
    min_nonzero
        Smallest magnitude of an admissible nonzero value: below it (1e-300, a denormal)
        a quantity is numerically zero, and dividing by it overflows downstream.
    unit
        The unit, for messages and documentation.

    Examples
    --------
    >>> TOLERANCE.describe(), TOLERANCE.contains(1.0), TOLERANCE.contains(0.0)
    ('a number in [1e-12, 1)', False, False)
    >>> MARGIN.describe(), MARGIN.contains(0.0), MARGIN.contains(5e-324)
    ('a number in [0, 1e+08], 0 or at least 1e-09', True, False)
    """

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    min_nonzero: float = 0.0
    unit: str = ""

    def contains(self, x: float) -> bool:
        """Whether the finite number ``x`` lies in the range."""
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below and (x == 0 or abs(x) >= self.min_nonzero)

    def describe(self) -> str:
        """The rule in words, e.g. ``"an integer in [1, 1000]"``."""

        def end(v: float) -> str:
            return f"{int(v)}" if self.integer and math.isfinite(v) else f"{v:g}"

        kind = "an integer" if self.integer else "a number"
        left = "(" if self.lo_open or math.isinf(self.lo) else "["
        right = ")" if self.hi_open or math.isinf(self.hi) else "]"
        unit = f" {self.unit}" if self.unit else ""
        tiny = f", 0 or at least {self.min_nonzero:g}" if self.min_nonzero else ""
        return f"{kind} in {left}{end(self.lo)}, {end(self.hi)}{right}{unit}{tiny}"


#: Largest magnitude of any matrix entry or unbounded real accepted (before range checks).
MAX_ENTRY = 1e12

REAL = Range(-MAX_ENTRY, MAX_ENTRY)
#: Counts of things (boxes, configurations): positive integers.
COUNT = Range(1, 10**6, integer=True)
#: Work budgets: boxes bounded by a branch and bound, SDPs solved by a design.
BOXES = Range(1, 10**12, integer=True)
SOLVES = Range(1, 10**6, integer=True)
#: Design requirements: a joint-torque disturbance bound, an initial-error radius (rad and
#: rad/s together) and an ISS gain ((rad, rad/s) per N m).
DISTURBANCE = Range(1e-9, 1e8, unit="N m")
ERROR_RADIUS = Range(1e-9, 1e4)
ISS_GAIN = Range(1e-9, 1e12)
#: Dask worker processes started on this machine (each imports CasADi and NumPy, about
#: 150 MB): 1024 of them would exhaust any workstation; a larger cluster is --scheduler's.
WORKERS = Range(1, 64, integer=True)
SAMPLES = Range(1, 100_000, integer=True)
#: Certified probes of one vmax bisection (``verify --vmax-probes``).
PROBES = Range(1, 1_000, integer=True)
#: Boxes of one vmax bisection, over all its probes (``verify --vmax-boxes``).
PROBE_BOXES = Range(1, 10**9, integer=True)
ITERATIONS = Range(1, 1_000, integer=True)
#: Random seeds (numpy's ``SeedSequence`` accepts any such integer).
SEED = Range(0, 2**32 - 1, integer=True)
#: Relative tolerances of enclosures and gaps: below 1, since a relative gap of 100% (a
#: lower end of 0 for a positive quantity) says nothing.
TOLERANCE = Range(1e-12, 1.0, hi_open=True)
#: Budgets: a millisecond to about 11.6 days.
BUDGET_S = Range(1e-3, 1e6, unit="s")
#: Eigenvalues of a stiffness (N m/rad or N/m) or damping (N m s/rad or N s/m) matrix:
#: from 1e-9 (a design with no damping floor returns about 1e-6) to 1e8, well above any
#: industrial joint's stiffness.
GAIN_EIGENVALUE = Range(1e-9, 1e8)
#: A stiffness floor or cap given on the command line.
STIFFNESS = Range(1e-9, 1e8)
#: A damping value or cap given on the command line.
DAMPING = Range(1e-9, 1e8)
#: A damping floor (0 allowed: no floor).
DAMPING_FLOOR = Range(0.0, 1e8, min_nonzero=1e-9)
#: Park and Choi's alpha, in (0, 1), kept a micro-unit away from both ends ((1 - alpha) /
#: alpha must stay a number).
ALPHA = Range(1e-6, 1.0 - 1e-6)
#: eps of the corrected certificate (1/s).
EPS = Range(1e-9, 1e6, unit="1/s")
#: mu in Kdot <= 2 mu K (1/s).
RATE = Range(0.0, 1e6, min_nonzero=1e-9, unit="1/s")
#: The iss margin c (P >= cI, Q >= cI).
MARGIN = Range(0.0, 1e8, min_nonzero=1e-9)
#: The weight of D in a design objective.
WEIGHT = Range(1e-9, 1e6)
#: Growth factor that counts as divergence in ``refute``.
GROWTH = Range(1.000001, 1e12)
#: A simulation step or horizon (s).
DURATION_S = Range(1e-9, 1e6, unit="s")
#: A time stamp in a scenario (s).
TIME_S = Range(0.0, 1e6, unit="s")
#: A joint position (rad or m): beyond 1000 a box means nothing physical.
JOINT_POSITION = Range(-1e3, 1e3)
#: A joint speed bound (rad/s or m/s).
JOINT_SPEED = Range(1e-9, 1e3)


def _out_of_range(where: str, value: Any, rng: Range, error: type[InputError]) -> InputError:
    return error(f"{where}: {value!r} is not {rng.describe()}")


def check_number(
    value: Any, where: str, rng: Range = REAL, *, error: type[InputError] = InputError
) -> float:
    """A parsed document's value as a float, if it is a real number inside ``rng``.

    Strings, booleans, lists and None are refused (a quoted ``"180"`` is a string: the file
    is wrong, not vimcert's guess); huge integers (``10**400``) and non-finite floats too.

    Parameters
    ----------
    value
        The value as parsed.
    where
        Its name, for the message (``"K0[1][0]"``).
    rng
        The admissible range.
    error
        The :class:`~vimcert.errors.InputError` subclass to raise.

    Examples
    --------
    >>> check_number(0.75, "alpha", ALPHA)
    0.75
    >>> check_number("abc", "q_min[0]")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: q_min[0]: 'abc' is a string, not a number
    >>> check_number(10**400, "K0[0][0]")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: K0[0][0]: an integer of about 401 digits is not a number in [-1e+12, 1e+12]
    """
    if isinstance(value, bool) or not isinstance(value, int | float):
        kind = "a string" if isinstance(value, str) else f"a {type(value).__name__}"
        if value is None:
            kind = "empty"
        raise error(f"{where}: {value!r} is {kind}, not a number")
    if isinstance(value, int) and abs(value) > 10**18:
        digits = int(abs(value).bit_length() * 0.30103) + 1  # str() of 10**5000 would raise
        raise error(f"{where}: an integer of about {digits} digits is not {rng.describe()}")
    x = float(value)
    if not math.isfinite(x):
        raise error(f"{where}: {value!r} is not finite")
    if rng.integer and x != int(x):
        raise _out_of_range(where, value, rng, error)
    if not rng.contains(x):
        raise _out_of_range(where, value, rng, error)
    return x


#: The one spelling of a number on the command line and in URDF attributes: ASCII digits,
#: an optional sign, decimal point and exponent. Python's ``float()`` also takes ``1_000``,
#: ``\u0661`` (an Arabic-Indic one) and surrounding whitespace; a flag is not Python source.
_REAL = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")
_NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)", re.IGNORECASE)


def parse_real(text: str, where: str, *, error: type[InputError] = InputError) -> float:
    """``text`` (surrounding blanks allowed) as a finite float, in the one accepted spelling.

    A literal that is not zero but underflows to 0 (``1e-400``) is refused too: it is not
    the number written.

    Examples
    --------
    >>> parse_real(" -1.5e3", "--q-min")
    -1500.0
    >>> parse_real("1_000", "--q-min")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: --q-min: '1_000' is not a number
    >>> parse_real("1e-400", "mass")
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: mass: '1e-400' underflows to 0
    """
    s = text.strip()
    if _NON_FINITE.fullmatch(s):
        raise error(f"{where}: {text!r} is not finite")
    if not _REAL.fullmatch(s):
        raise error(f"{where}: {text!r} is not a number")
    value = float(s)
    if not math.isfinite(value):
        raise error(f"{where}: {text!r} is not finite")
    mantissa = re.split("[eE]", s)[0]
    if value == 0.0 and any(c in "123456789" for c in mantissa):
        raise error(f"{where}: {text!r} underflows to 0")
    return value


def parse_number(
    text: str, where: str, rng: Range = REAL, *, error: type[InputError] = InputError
) -> float:
    """A flag's text as a number inside ``rng`` (``"inf"``, ``"nan"`` and junk refused).

    The spelling is that of :func:`parse_real` (integers: digits with an optional sign).

    Examples
    --------
    >>> parse_number("1e-3", "--tol", TOLERANCE)
    0.001
    >>> parse_number("inf", "--budget", BUDGET_S)
    Traceback (most recent call last):
    ...
    vimcert.errors.InputError: --budget: 'inf' is not finite
    """
    s = text.strip()
    if rng.integer:
        if not _INTEGER.fullmatch(s):
            raise error(f"{where}: {text!r} is not an integer")
        if len(s.lstrip("+-")) > 18:
            raise error(f"{where}: {text!r} is not {rng.describe()}")
        value: float = int(s, 10)
    else:
        value = parse_real(text, where, error=error)
        if s.isdigit() and len(s) > 18:
            raise error(f"{where}: {text!r} is not {rng.describe()}")
    if not rng.contains(value):
        raise error(f"{where}: {text!r} is not {rng.describe()}")
    return value
