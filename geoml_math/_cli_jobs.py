"""``geoml-math check --jobs N``: work on many files in parallel processes,
results in the order the files were given.

:func:`in_order` runs a picklable function over the items, in this process
for one job (or one item) and else in a :class:`~concurrent.futures.
ProcessPoolExecutor` of spawned processes: spawned, not forked, so that a
worker starts from a clean interpreter (no copy of the parent's threads,
locks or open bars) and behaves as it would on any platform.  Workers
ignore Ctrl-C: the parent, which gets it too, stops them.
"""

from __future__ import annotations

import threading

__all__ = ["in_order"]


def _ignore_interrupts() -> None:
    """A worker's initializer: Ctrl-C is the parent's to handle."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def in_order(work, items, *, jobs: int, progress=None):
    """Yield ``work(item)`` for each of ``items``, in their order.

    Parameters
    ----------
    work : callable
        A picklable function of one argument (a module-level function, or a
        :func:`functools.partial` of one) when ``jobs > 1``.
    items : sequence
        What ``work`` is called on.
    jobs : int
        Processes to run at a time; 1 runs ``work`` here, one item after
        another.  No more processes are started than there are items.
    progress : callable, optional
        With ``jobs > 1``, called as ``progress("files", done, total)`` as
        each item finishes (from a thread of this process).

    Yields
    ------
    result
        ``work(item)``, in the order of ``items``; an exception ``work``
        raises is raised here, when its item's turn comes.

    Examples
    --------
    >>> list(in_order(abs, [-3, 1, -2], jobs=1))
    [3, 1, 2]
    """
    items = list(items)
    jobs = min(jobs, len(items))
    if jobs <= 1:
        for item in items:
            yield work(item)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_ignore_interrupts,
    )
    finished = False
    try:
        futures = [pool.submit(work, item) for item in items]
        if progress is not None:
            _count_done(futures, progress)
        for future in futures:
            yield future.result()
        finished = True
    finally:
        if not finished:  # an error, Ctrl-C, SIGTERM or the caller stopped
            _stop_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)


def _count_done(futures, progress) -> None:
    """Report ``progress("files", done, total)`` as each future finishes."""
    lock, done, total = threading.Lock(), [0], len(futures)
    progress("files", 0, total)

    def tick(_future):
        with lock:
            done[0] += 1
            progress("files", done[0], total)

    for future in futures:
        future.add_done_callback(tick)


def _stop_workers(pool) -> None:
    """End the pool's processes now rather than after their current item."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14+
    if terminate is not None:
        terminate()
        return
    # Before 3.14 the executor offers no way to end a running task: its
    # processes (a private mapping) are terminated one by one.
    for process in list(getattr(pool, "_processes", {}).values()):
        process.terminate()
