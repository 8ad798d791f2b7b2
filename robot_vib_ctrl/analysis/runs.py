"""
A run file as analysis-ready arrays (no ROS): :func:`load_run` -> :class:`RunData`.

Works for offline runs and for ROS recordings alike: task-space signals are paired with the
joint states by header stamp, commands keep their own (log) time axis.
"""

import json
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .. import topics as T
from ..core import RunData
from ..recording import read_run, RunFileError
from ..stamps import seconds_to_ns  # the robot's own summary: report == sim

FloatArray = NDArray[np.float64]

REQUIRED = (T.JOINT_STATES, T.COMMANDS, T.EE_POSITION, T.X_DES)


def _paired(t_ref_ns: np.ndarray, td) -> FloatArray:
    """Values of a stamped 3-vector topic at the reference stamps (NaN where absent)."""
    out = np.full((len(t_ref_ns), 3), np.nan)
    stamps = np.round(td.stamp * 1e9).astype(np.int64)
    idx = np.searchsorted(stamps, t_ref_ns)
    idx = np.clip(idx, 0, max(len(stamps) - 1, 0))
    ok = len(stamps) > 0
    if ok:
        hit = stamps[idx] == t_ref_ns
        out[hit] = td['data'][idx[hit]]
    return out


def _tick_stats(path, td) -> dict:
    """Join the batches of ``/sim_robot/tick_stats``: label -> (M,) array."""
    if td.fields:                      # batches of one size: decoded in bulk
        batches = [(td.labels, row) for row in td['data']]
    else:                              # the last batch of a run is shorter
        batches = [([(d.label, d.size) for d in m.layout.dim],
                    np.asarray(m.data, dtype=float)[m.layout.data_offset:]) for m in td.messages]
    parts = {label: [] for label in T.TICK_STATS_LABELS}
    for i, (labels, data) in enumerate(batches):
        sizes = dict(labels)
        if set(sizes) != set(parts) or len(set(sizes.values())) != 1 \
                or sum(sizes.values()) != len(data):
            raise RunFileError(f'{path}: {T.TICK_STATS} message {i} has segments {labels} '
                               f'and {len(data)} values; expected one value per tick in each '
                               f'of {list(T.TICK_STATS_LABELS)}')
        offset = 0
        for label, size in labels:
            parts[label].append(data[offset:offset + size])
            offset += size
    return {label: np.concatenate(v) if v else np.zeros(0) for label, v in parts.items()}


def load_run(path, label: str | None = None, start: float | None = None,
             end: float | None = None, progress=None) -> RunData:
    """
    Read a run directory or .mcap into :class:`RunData`.

    The time range is in seconds, optional; ``progress`` as
    :func:`robot_vib_ctrl.recording.read_run`.

    Raises :class:`RunFileError` with a clear message for an unreadable file or a run that
    lacks one of the required topics (joint states, commands, ee position, x_des).
    """
    run = read_run(path, start_ns=None if start is None else seconds_to_ns(start),
                   end_ns=None if end is None else seconds_to_ns(end), progress=progress)
    missing = [t for t in REQUIRED if t not in run.topics or len(run.topics[t]) == 0]
    if missing:
        raise RunFileError(f'{path}: not a robot_vib_ctrl run, it has no messages on '
                           f'{", ".join(missing)} (topics: {sorted(run.topics)})')
    js = run.get(T.JOINT_STATES)
    if not js.fields:
        raise RunFileError(f'{path}: {T.JOINT_STATES} changes joint names or sizes mid-run')
    t_ns = np.round(js.stamp * 1e9).astype(np.int64)
    cmd = run.get(T.COMMANDS)
    config = {}
    meta = run.metadata.get(T.RUN_METADATA, {})
    for key in ('sim_robot', 'controller', 'reference', 'run'):
        if key in meta:
            try:
                config[key] = json.loads(meta[key])
            except ValueError:
                config[key] = {}
    absent = [] if meta else ['run configuration (MCAP metadata)']

    def paired(topic):
        """Return a stamped 3-vector topic at the joint-state stamps (NaN without it)."""
        if topic in run.topics and len(run.topics[topic]):
            return _paired(t_ns, run.get(topic))
        return np.full((len(t_ns), 3), np.nan)
    data = RunData(js.stamp, js['position'], js['velocity'], js['effort'],
                   paired(T.EE_POSITION), paired(T.X_DES), paired(T.XD_DES), cmd.t,
                   cmd['data'], joints=list(js.names), label=label or Path(path).name,
                   path=Path(path), config=config, missing=absent)
    if T.GT_BASE_ACCELERATION in run.topics and len(run.topics[T.GT_BASE_ACCELERATION]):
        gt = run.get(T.GT_BASE_ACCELERATION)
        data.t_xi, data.xi = gt.stamp, gt['data']
        data.x_true = paired(T.GT_EE_POSITION) if T.GT_EE_POSITION in run.topics else None
    else:
        data.missing.append('ground truth (base acceleration xi)')
    if T.ADAPTIVE_STATE in run.topics and run.topics[T.ADAPTIVE_STATE].fields:
        est = run.get(T.ADAPTIVE_STATE)
        data.t_est = est.t
        data.labels = list(est.labels)
        data.estimates = {lab: est.segment(lab) for lab, _ in est.labels}
    else:
        data.missing.append('adaptive estimates')
    if T.ROBOT_MODE in run.topics and run.topics[T.ROBOT_MODE].messages:
        modes = run.get(T.ROBOT_MODE)
        data.modes = [(float(t), m.data) for t, m in zip(modes.t, modes.messages, strict=True)]
    if T.TICK_STATS in run.topics and len(run.topics[T.TICK_STATS]):
        data.tick_stats = _tick_stats(path, run.get(T.TICK_STATS))
    firmware = run.metadata.get(T.FIRMWARE_METADATA)
    if firmware:                                    # an offline run's firmware counters
        data.info['firmware'] = {'limited_periods': int(firmware['limited_periods']),
                                 'faults': json.loads(firmware['faults'])}
    return data


def differing_settings(runs: list[RunData]) -> list[str]:
    """Per run, a short label of the configuration values that differ between the runs."""
    from ..core import flatten
    flats = [{k: json.dumps(v) for k, v in flatten(r.config).items()} for r in runs]
    keys = sorted(set().union(*flats)) if flats else []
    diff = [k for k in keys if len({f.get(k) for f in flats}) > 1]
    diff.sort(key=lambda k: not k.endswith('.type'))      # a different controller first
    labels = []
    for r, f in zip(runs, flats, strict=True):
        # the values this run has (another controller's gains are not "-" here)
        parts = [f'{k.split(".")[-1]}={f[k].strip(chr(34))}' for k in diff if k in f][:3]
        labels.append(', '.join(parts) if parts else r.label)
    return labels
