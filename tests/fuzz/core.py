"""The oracle's vocabulary: outcomes, the per-input watchdog, the checks.

Every input ends in exactly one outcome.  Two are fine: ``valid`` (the call
returned and its result passed the target's checks) and ``error`` (a clean
refusal: ``ValueError`` or ``TypeError``, naming the file for a reader, exit
2 in one line for the command).  The others are the failure classes, each
expected to be 0:

``hang``      the input ran past its time limit
``wrong``     a wrong answer: non-finite output from finite input, or two
              readers that disagree on the same file
``foreign``   an exception type other than ``ValueError`` / ``TypeError``
              (``MemoryError`` included: a size that does not fit is a
              ``ValueError`` saying so), or a subclass of theirs from
              another library (NumPy's ``LinAlgError``, ezdxf's errors)
``traceback`` the command printed a traceback or ``INTERNAL ERROR``, or more
              than one line for one bad file
``unclear``   a reader's error that does not name the file
``stray``     a temporary file left beside an output
``mutated``   an input array or file changed by the call

``nan_out`` is counted beside them but is not a failure: non-finite input
accepted and carried to the output (the library documents where).
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FINE = ("valid", "error")
FAILURES = ("hang", "wrong", "foreign", "traceback", "unclear", "stray", "mutated")
INFO = ("nan_out",)
OUTCOMES = FINE + FAILURES + INFO
CLEAN_ERRORS = (ValueError, TypeError)


class Hang(BaseException):
    """Raised by the watchdog's alarm: a BaseException, so that no
    ``except Exception`` in the code under test can swallow it."""


@dataclass
class Outcome:
    """What one input did."""

    kind: str
    detail: str = ""

    def __post_init__(self):
        assert self.kind in OUTCOMES, self.kind


@dataclass
class Case:
    """One generated input: what it is (for the reproducer) and whether every
    number in it is finite and every argument well formed (``valid``)."""

    target: str
    index: int
    describe: str
    valid: bool = True
    payload: Any = None
    files: list[Path] = field(default_factory=list)


# --- the watchdog -------------------------------------------------------------

#: An input starved of CPU by other jobs is a hang after this many times its
#: time limit on the clock, whatever CPU it got.
STARVED_LIMIT = 3


@contextmanager
def watchdog(seconds: float):
    """Raise :class:`Hang` in the main thread once ``seconds`` have passed
    both on the clock and in this process's CPU time (its threads' and the
    children it waited for), or :data:`STARVED_LIMIT` times ``seconds`` on
    the clock alone.

    On a machine whose cores other jobs share, ten seconds of the clock can
    be three of CPU: the clock alone would call a starved input hung.  So
    when the clock's alarm rings before the CPU time is spent, it is set
    again for the CPU time left, up to the starved limit (which also catches
    a wait that spends no CPU).  Interrupts Python code only; a C call that
    never returns is the supervisor's business (:mod:`tests.fuzz.run` kills
    a worker silent on one input for 30 s past the longest such alarm).
    ``fired`` in the yielded dict is set even if the code under test catches
    and replaces the exception.
    """
    state = {"fired": False}
    start, clock = _cpu_seconds(), time.monotonic()

    def _alarm(signum, frame):
        left = seconds - (_cpu_seconds() - start)
        late = STARVED_LIMIT * seconds - (time.monotonic() - clock)
        if left > 0.05 and late > 0.05:  # starved: wait for the CPU time due
            signal.setitimer(signal.ITIMER_REAL, min(left, late))
            return
        state["fired"] = True
        raise Hang(f"still running after {seconds:g} s")

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield state
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def guarded(fn, seconds: float):
    """``fn()`` under the watchdog: ``(result, exception, fired)``."""
    try:
        with watchdog(seconds) as state:
            try:
                return fn(), None, state["fired"]
            except Hang:
                raise
            except BaseException as exc:
                if isinstance(exc, KeyboardInterrupt) and not state["fired"]:
                    raise
                return None, exc, state["fired"]
    except Hang as exc:
        return None, exc, True


def classify_exception(exc: BaseException, fired: bool) -> Outcome:
    """The outcome of a call that raised ``exc``."""
    if fired or isinstance(exc, Hang):
        return Outcome("hang", str(exc))
    name = type(exc).__name__
    home = type(exc).__module__.split(".")[0]
    if isinstance(exc, CLEAN_ERRORS) and home in ("builtins", "geoml_math"):
        return Outcome("error", f"{name}: {_first_line(exc)}")
    return Outcome("foreign", f"{type(exc).__module__}.{name}: {_first_line(exc)}")


def _first_line(exc) -> str:
    text = str(exc).strip().splitlines()
    return text[0][:300] if text else ""


def _cpu_seconds() -> float:
    """CPU seconds of this process (every thread) and its waited children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


# --- inputs never change ------------------------------------------------------


def snapshot(value):
    """A deep copy of the arrays (and lists) in ``value``, to compare after."""
    try:
        return copy.deepcopy(value)
    except Exception:
        return _UNCOPYABLE


_UNCOPYABLE = object()


def same(a, b) -> bool:
    """``a`` unchanged from its snapshot ``b`` (NaN equal to NaN)."""
    if b is _UNCOPYABLE:
        return True
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            return False
        if a.dtype != b.dtype or a.shape != b.shape:
            return False
        if a.dtype.kind in "fc":
            return bool(np.array_equal(a, b, equal_nan=True))
        if a.dtype.kind == "O":
            return all(same(x, y) for x, y in zip(a.reshape(-1), b.reshape(-1)))
        return bool(np.array_equal(a, b))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (float, np.floating)) and isinstance(b, (float, np.floating)):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, (int, str, bytes, complex, type(None))):
        return type(a) is type(b) and a == b
    return True  # another object: an identity is all it would compare


def file_digest(path: Path) -> str | None:
    """The SHA-256 of a file's bytes (None when it is not a regular file)."""
    try:
        if not path.is_file():
            return None
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


# --- results ------------------------------------------------------------------


def non_finite(value, depth: int = 0) -> str | None:
    """Where a float in ``value`` (arrays, tensors, tuples, scalars) is NaN or
    infinite, or None when every one is finite."""
    if depth > 4 or value is None or isinstance(value, (str, bytes, bool)):
        return None
    if hasattr(value, "numpy") and callable(value.numpy):  # a tf.Tensor
        try:
            value = value.numpy()
        except Exception:
            return None
    if isinstance(value, (float, np.floating, complex, np.complexfloating)):
        return None if np.isfinite(value) else f"scalar {value!r}"
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "fc" or value.size == 0:
            return None
        bad = ~np.isfinite(value)
        if bad.any():
            where = np.argwhere(bad)[0].tolist()
            return (
                f"{value.shape} array has {int(bad.sum())} non-finite, first at {where}"
            )
        return None
    if isinstance(value, (tuple, list)):
        for k, item in enumerate(value[:64]):
            where = non_finite(item, depth + 1)
            if where:
                return f"[{k}] {where}"
    return None
