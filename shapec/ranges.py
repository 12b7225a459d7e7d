"""Range checks of option values, the one place every command and sweep spec asks.

Each validator takes the option's name (``--robots``, or ``dam:timeout`` for a sweep run) and
the value as given, and returns it checked and converted, or raises an ``OptionError`` that
names the option in one line: counts, seeds, durations (``inf``, ``nan`` and huge values
included) and lists of seeds that are described, never materialised.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

from shapec.errors import OptionError

#: Largest seed: numpy takes any non-negative integer; results tables and JSON keep 64 bits.
MAX_SEED = 2**63 - 1
#: Largest swarm: rule Five (5 robots per module) of the largest organism (100,000 modules,
#: ``shapec.lattice.MAX_MODULES``; not imported, so the CLI starts without numpy).
MAX_ROBOTS = 5 * 100_000
#: Longest duration in seconds (simulated or wall): about 115 days.
MAX_SECONDS = 1e7
#: Most worker processes of one sweep.
MAX_WORKERS = 1024
#: Most runs of one sweep (its run list is held while the sweep runs).
MAX_RUNS = 100_000
#: Longest number text read (digits): longer ones are refused before ``int()`` sees them.
MAX_DIGITS = 40
#: Widest DAM arena and widest map, in robot sizes / cells (an arena of 500,000 robots at the
#: auto density is about 3,540 sizes wide).
MAX_SIDE = 10_000


def _integer(option: str, value: object) -> int:
    if isinstance(value, str):
        return parse_whole(option, value)
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise OptionError(option, f"must be an integer, got {value!r}")
    return value


def _shown(text: str) -> str:
    """``text`` as a message quotes it: a long one by its length, not in full."""
    return repr(text) if len(text) <= 24 else f"{text[:12]!r}... ({len(text):,} characters)"


def parse_whole(option: str, text: object, what: str = "") -> int:
    """An integer written in ASCII digits (an optional sign), at most ``MAX_DIGITS`` long.

    ``int()`` would take Unicode digits such as '٣' (and refuse '²' with a traceback's
    ValueError) and, past 4,300 digits, fail with
    a message about Python's limits; both are refused here in one line naming ``option``.
    """
    if isinstance(text, int) and not isinstance(text, bool):
        return text
    label = f"{what} " if what else ""
    raw = str(text).strip()
    digits = raw.lstrip("+-")
    if not (digits.isascii() and digits.isdigit()) or len(raw) - len(digits) > 1:
        raise OptionError(option, f"{label}expects a whole number, got {_shown(raw)}")
    if len(digits) > MAX_DIGITS:
        raise OptionError(option, f"{label}is a number of {len(digits):,} digits; too large")
    return int(raw)


def parse_real(option: str, text: object, what: str = "") -> float:
    """A finite number written in ASCII (``1e3``, ``0.5``; no ``inf``, ``nan`` or ``1_0``)."""
    if isinstance(text, int | float) and not isinstance(text, bool):
        value = float(text)
    else:
        raw = str(text).strip()
        if not raw.isascii() or len(raw) > 2 * MAX_DIGITS or "_" in raw:
            raise OptionError(option, f"{what + ' ' if what else ''}expects a number, "
                              f"got {_shown(raw)}")  # fmt: skip
        try:
            value = float(raw)
        except ValueError:
            raise OptionError(option, f"{what + ' ' if what else ''}expects a number, "
                              f"got {_shown(raw)}") from None  # fmt: skip
    if not math.isfinite(value):
        raise OptionError(option, f"{what + ' ' if what else ''}must be finite, got {text!r}")
    return value


def within(
    option: str, what: str, value: float, low: float, high: float, unit: str = "",
    *, above: bool = False,
) -> float:
    """``value`` if ``low <= value <= high`` (``low < value`` if ``above``), else an
    OptionError ``WHAT must be LOW to HIGH UNIT, got VALUE`` naming ``option``."""
    ok = (low < value if above else low <= value) and value <= high
    if not ok:
        name = f"{what} " if what else ""
        noun = f" {unit}" if unit else ""
        span = f"more than {_num(low)} and at most" if above else f"{_num(low)} to"
        raise OptionError(option, f"{name}must be {span} {_num(high)}{noun}, got {_num(value)}")
    return value


def _num(value: float) -> str:
    """A number for a message: ``10,000,000``, ``0.5``, ``1e+308``."""
    if float(value).is_integer() and abs(value) < 1e15:
        return f"{int(value):,}"
    return f"{value:g}"


def count(option: str, value: object, low: int = 0, high: int = MAX_ROBOTS, what: str = "") -> int:
    """An integer in ``[low, high]``; ``what`` says what it counts in the message."""
    n = _integer(option, value)
    if not low <= n <= high:
        noun = f" {what}" if what else ""
        raise OptionError(option, f"must be {low:,} to {high:,}{noun}, got {n:,}")
    return n


def robots(option: str, value: object, low: int = 0) -> int:
    """A swarm size: ``low`` (0 = rule Five for DAM) up to ``MAX_ROBOTS``."""
    return count(option, value, low, MAX_ROBOTS, "robots")


def workers(option: str, value: object) -> int:
    """A number of worker processes (0: run in this process)."""
    return count(option, value, 0, MAX_WORKERS, "worker processes")


def seed(option: str, value: object) -> int:
    """A random seed: a non-negative integer of at most 63 bits."""
    n = _integer(option, value)
    if n < 0:  # numpy seeds its generators from non-negative integers only
        raise OptionError(option, f"must not be negative, got {n:,}")
    return count(option, n, 0, MAX_SEED)


def seconds(option: str, value: object, allow_inf: bool = False) -> float:
    """A positive, finite duration up to ``MAX_SECONDS`` (``inf`` = no limit if allowed)."""
    if isinstance(value, bool) or not isinstance(value, int | float | str):
        raise OptionError(option, f"must be a number of seconds, got {value!r}")
    try:
        t = float(value)
    except ValueError:
        raise OptionError(option, f"must be a number of seconds, got {value!r}") from None
    if math.isinf(t) and t > 0 and allow_inf:
        return t
    if math.isnan(t) or not 0 < t <= MAX_SECONDS:
        limit = " (or inf: no limit)" if allow_inf else ""
        raise OptionError(
            option, f"must be more than 0 and at most {MAX_SECONDS:,.0f} seconds{limit}, got {t}"
        )
    return t


@dataclass(frozen=True)
class Seeds(Sequence[int]):
    """Distinct seeds, either a range (``count`` from ``start``) or an explicit tuple.

    A range is never written out: ``--seeds 99999999999`` costs nothing until it is used,
    and ``len`` tells a sweep how many runs it would make.
    """

    start: int = 0
    stop: int = 1
    listed: tuple[int, ...] | None = None

    def __len__(self) -> int:
        return len(self.listed) if self.listed is not None else self.stop - self.start

    def __iter__(self) -> Iterator[int]:
        return iter(self.listed if self.listed is not None else range(self.start, self.stop))

    def __getitem__(self, i):  # type: ignore[no-untyped-def, override]
        return (self.listed if self.listed is not None else range(self.start, self.stop))[i]

    def to_json(self) -> list[int] | dict[str, int]:
        """A list, or ``{start, count}`` for a range (as a sweep spec writes it)."""
        if self.listed is not None:
            return list(self.listed)
        return {"start": self.start, "count": self.stop - self.start}


def seed_range(option: str, start: object, number: object) -> Seeds:
    """``number`` seeds from ``start``, each a valid seed."""
    first = seed(option, start)
    n = _integer(option, number)
    if n < 1:
        raise OptionError(option, f"must name at least one seed, got a count of {n:,}")
    if n > MAX_SEED:  # len() of the range must fit a machine integer
        raise OptionError(option, f"names at most {MAX_SEED:,} seeds, got {n:,}")
    if first + n - 1 > MAX_SEED:
        raise OptionError(option, f"seeds go up to {MAX_SEED:,}, got {first + n - 1:,}")
    return Seeds(first, first + n)


def seed_list(option: str, values: Sequence[object]) -> Seeds:
    """Listed seeds, duplicates dropped, order kept."""
    if not values:
        raise OptionError(option, "must name at least one seed")
    if len(values) > MAX_RUNS:
        raise OptionError(option, f"lists more than {MAX_RUNS:,} seeds")
    return Seeds(listed=tuple(dict.fromkeys(seed(option, v) for v in values)))


def runs(option: str, total: int) -> int:
    """The size of a sweep: at most ``MAX_RUNS`` runs."""
    if total > MAX_RUNS:
        raise OptionError(
            option, f"the sweep would make {total:,} runs; a sweep makes at most {MAX_RUNS:,}"
        )
    return total
