"""The progress display of ``geoml-math``: one tqdm bar on stderr.

A command reports ``progress(phase, done, total)`` as it goes (the readers
and :func:`geoml_math.validate.validate` take such a callable); the bar names
the file and the phase, counts ``done`` of ``total`` in the phase's unit and
gives its ETA.  It is drawn only when stderr is a terminal and ``-q`` was not
given, so that a redirected log never holds a carriage return, and only once
a file has taken :data:`DELAY` seconds, so that a small file flashes
nothing.  File-derived text (the file's name) goes through
:func:`~geoml_math._cli_table.printable`.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time
from typing import Any

from geoml_math._cli_table import printable

__all__ = ["DELAY", "PHASES", "Progress", "is_terminal"]

#: Seconds a file must take before its bar is drawn.
DELAY = 0.5

#: What each phase reported is called on the bar, and its unit (bytes are
#: shown scaled: kB, MB).  Phases not named here are shown as reported.
PHASES = {
    "loading": ("loading", "B"),
    "scanning": ("scanning", "B"),
    "parsing": ("reading", "B"),
    "entities": ("entities", " entities"),
    "files": ("files", " files"),
    "layers": ("layers", " layers"),
}


def is_terminal(stream) -> bool:
    """Whether ``stream`` is a terminal (False for a file, pipe or closed one)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError, OSError):
        return False


class Progress:
    """``progress(phase, done, total)`` drawn as one tqdm bar on ``stream``.

    Parameters
    ----------
    label : str
        What the bar is about (a file name), escaped before it is shown.
    quiet : bool
        Draw nothing (``-q``).
    stream : text stream, optional
        Where to draw, default ``sys.stderr`` at construction; nothing is
        drawn unless it is a terminal.
    delay : float, optional
        Seconds from the first report before anything is drawn (default
        :data:`DELAY`).

    Notes
    -----
    Each new phase restarts the count and the ETA on the same line; the
    line is cleared by :meth:`close` (also on the way out of ``with``), and
    :meth:`clear` / :meth:`redraw` let a caller print between updates.
    Reports may come from another thread (the DXF reader polls its parser
    from one): a lock serialises them.
    """

    def __init__(self, label, *, quiet: bool, stream=None, delay: float | None = None):
        self.stream = sys.stderr if stream is None else stream
        self.enabled = not quiet and is_terminal(self.stream)
        self.label = printable(str(label))
        self.delay = DELAY if delay is None else delay
        self.phase: str | None = None
        self.start: float | None = None
        self.bar: Any = None  # a tqdm bar once drawn (tqdm ships no types)
        self.lock = threading.Lock()

    def __call__(self, phase: str, done: float = 0, total: float = 0) -> None:
        if not self.enabled:
            return
        with self.lock:
            now = time.perf_counter()
            if self.start is None:
                self.start = now
            new = phase != self.phase
            self.phase = phase
            if self.bar is None:
                if now - self.start < self.delay:
                    return
                self._open(phase, total)
                new = True
            elif new:
                self._start_phase(phase, total)
            if total and self.bar.total != total:
                self.bar.total = total
            # a display is never worth a failed command: older tqdm releases
            # (4.67-4.68) overflow formatting an ETA just after a phase starts
            with contextlib.suppress(OverflowError, ZeroDivisionError):
                if new:  # drawn at once, where the phase stands
                    self.bar.n = done
                    self.bar.refresh()
                else:
                    self.bar.update(done - self.bar.n)

    def _open(self, phase: str, total: float) -> None:
        from tqdm import tqdm

        name, unit = PHASES.get(phase, (phase, ""))
        self.bar = tqdm(
            total=total or None,
            desc=self._desc(phase),
            unit=unit or " steps",
            unit_scale=unit == "B",
            unit_divisor=1024 if unit == "B" else 1000,
            file=self.stream,
            leave=False,
            dynamic_ncols=True,
            mininterval=0.2,
        )

    def _start_phase(self, phase: str, total: float) -> None:
        """The same line, counting the new phase from 0 with its own ETA."""
        name, unit = PHASES.get(phase, (phase, ""))
        self.bar.unit = unit or " steps"
        self.bar.unit_scale = unit == "B"
        self.bar.unit_divisor = 1024 if unit == "B" else 1000
        self.bar.set_description_str(self._desc(phase), refresh=False)
        self.bar.reset(total=total or float("inf"))  # inf: unknown

    def _desc(self, phase: str) -> str:
        return f"{self.label}: {printable(PHASES.get(phase, (phase,))[0])}"

    def within(self, step: str):
        """A ``progress`` callable for the phases of one step of a command:
        each shown as ``step: phase`` (clean's ``checking: weld``)."""
        return lambda phase, done=0, total=0: self(f"{step}: {phase}", done, total)

    def clear(self) -> None:
        """Wipe the bar's line, to print something in its place."""
        with self.lock:
            if self.bar is not None:
                self.bar.clear()

    def redraw(self) -> None:
        """Draw the bar again after :meth:`clear`."""
        with self.lock:
            if self.bar is not None:
                self.bar.refresh()

    def close(self) -> None:
        """Wipe the bar and stop drawing (further reports draw nothing)."""
        with self.lock:
            self.enabled = False
            if self.bar is not None:
                self.bar.close()
                self.bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
