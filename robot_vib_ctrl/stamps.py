"""
Time on the wire and in run files: int nanoseconds of simulation time (one conversion).

Simulation time ``t`` [s] is stamped ``round(t * 1e9)`` ns; offline run files, the ROS nodes and
the recorder all use these two functions, so a lockstep recording and an offline one carry the
same stamps.
"""

NS_PER_S = 1_000_000_000


def seconds_to_ns(t: float) -> int:
    """Convert simulation time [s] to int nanoseconds (rounded to the nearest ns)."""
    return int(round(t * 1e9))


def ns_to_seconds(ns: int) -> float:
    """Convert int nanoseconds to seconds."""
    return ns / 1e9
