"""
Progress bars of long runs, offline and over ROS.

A tqdm bar of simulated time with the rate in real-time units, counted from the first update
(start-up is not counted), and a bar of work items (runs, trials) with its ETA.
"""

from contextlib import contextmanager
import sys
import time

from tqdm import tqdm


def progress_bar(desc: str):
    """
    Return ``(bar, update)``: ``update(t_sim, duration)`` moves the bar.

    ``update.status(text)`` shows what happens before the first update (start-up);
    ``bar.close()`` ends it.
    """
    bar = tqdm(total=1.0, desc=desc, file=sys.stderr, dynamic_ncols=True,
               bar_format='{desc} {percentage:3.0f}%|{bar}|')
    first: list = []            # (t_sim, wall) of the first update: start-up is not counted
    last: list = [None]         # the simulation time shown: the rate changes only with it

    def update(t_sim: float, duration: float) -> None:
        if t_sim == last[0]:
            return
        last[0] = t_sim
        now = time.perf_counter()
        if not first:
            first.append((t_sim, now))
        bar.total = duration
        bar.n = t_sim
        t0, w0 = first[0]
        wall = now - w0
        rate = f', {(t_sim - t0) / wall:.2f}x real time' if wall > 0 and t_sim > t0 else ''
        bar.set_description_str(f'{desc}: t = {t_sim:.2f}/{duration:.1f} s{rate}')

    def status(text: str) -> None:
        if not first:
            bar.set_description_str(f'{desc}: {text}')
    update.status = status
    return bar, update


@contextmanager
def count_bar(total: int, unit: str, desc: str, quiet: bool = False):
    """
    Yield ``update(done, total)``, a bar of work items with its ETA (nothing if ``quiet``).

    The bar is closed when the block ends, by an error too.
    """
    bar = None if quiet else tqdm(total=total, unit=unit, file=sys.stderr,
                                  dynamic_ncols=True, desc=desc)

    def update(done: int, total_now: int) -> None:
        if bar is not None:
            bar.total = max(total_now, done)
            bar.n = done
            bar.refresh()
    try:
        yield update
    finally:
        if bar is not None:
            bar.close()
