"""
Running a study: tasks of batched rollouts, on local processes or on Ray, written as they end.

A task is one case and a chunk of its seeds, run as one batch
(:func:`robot_vib_ctrl.core.simulate_rows`: batched in the sampled mode, seed by seed
in the continuous one).  :func:`run_task` is the one task
function: the local executor (a process pool on every core) and Ray (``--address``) both run
it, so a row is the same wherever it ran, and row (case, k) is ``robot_vib_ctrl run`` of the
case with ``--seed k``.

The study directory:

* ``study.json``: the spec, the package and dependency versions, the machine;
* ``rows/part-*.parquet``: the rows of each finished task, written to a temporary name and
  renamed (a killed study leaves whole parts only);
* ``rows.parquet``: every row, once the study is complete;
* ``summary.md``, ``summary.json`` and ``figures/``.

Run again on the same directory, a study runs only the rows no part holds (resume); a
directory of another study is refused.

Faults: Ray runs a task again (up to :data:`RAY_RETRIES` times) when its worker process or its
node dies, never after the task's own error; a part's result is taken once, so every row is
stored once.  A fault Ray cannot recover, a local worker that dies, or a part that cannot be
written (a full disk) stops the study with one line (:class:`StudyStopped`): what failed, the
rows kept, and to run the same command again, which goes on from them.
"""

from concurrent.futures import as_completed, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
import datetime as _dt
import importlib.metadata
import json
import multiprocessing
import os
from pathlib import Path
import platform
import shutil
import sys
import tempfile
import time
from typing import Any, Callable, Iterable

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from ..core import (
    controller_class,
    controller_robot,
    describe,
    plugin_version,
    Robot,
    section,
    simulate_rows,
)
from ..recording import os_error_reason
from .spec import StudySpec

#: the only address a local Ray instance uses
LOOPBACK = '127.0.0.1'
#: Ray's switch of a single-machine instance (default on Windows and macOS): its node, and every
#: server, keep a loopback node IP instead of the machine's routable address.  Ray reads it once,
#: when ``ray`` is first imported, so it is set here, before :func:`start_ray` imports ray.
RAY_SINGLE_MACHINE = 'RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER'
os.environ.setdefault(RAY_SINGLE_MACHINE, '0')
#: how many times Ray runs a task again after a system failure (its worker or node died)
RAY_RETRIES = 3
#: packages whose versions go into study.json
DEPENDENCIES = ('numpy', 'scipy', 'numba', 'pin', 'pyarrow', 'ray', 'optuna', 'PyYAML')
#: metrics with one value per axis / per joint, stored element by element
VECTORS = {'max_err_transient': 3, 'max_err_steady': 3, 'max_cmd': None,
           'max_cmd_after_10ms': None, 'max_cmd_steady': None, 'max_cmd_step': None}
#: the scalar metrics of a row (summaries and tuning): name -> description
SCALARS = {
    'steady_max_err': 'max_j max|x~_j| over the last 10 s [m]',
    'mean_sq_err_steady': 'E|x~|^2 over the last 10 s [m^2]',
    'transient_max_err': 'max_j max|x~_j| for t <= 2 s [m]',
    'peak_cmd': 'max_i max|qd_ci| for t > 10 ms [rad/s]',
    'peak_cmd_step': 'max_i max|qd_ci(k) - qd_ci(k-1)| [rad/s]',
    'peak_cmd_steady': 'max_i max|qd_ci| over the last 10 s [rad/s]',
    'cmd_limited_s': 'time max_i |qd_ci| was at the command limit [s]',
    'cmd_limited_until': 'the last time at the command limit [s]',
    'firmware_limited_s': "time the firmware's limits changed the held command [s]",
    'firmware_faults': 'faults of the firmware (reflexes, stops)',
}


class StudyStopped(ValueError):
    """
    A study stopped on a fault: one line (what failed, the rows kept, how to go on).

    A ValueError, so that the command line prints the line alone (exit status 2).
    """


def flatten_metrics(m: dict[str, Any] | None, n: int) -> dict[str, Any]:
    """
    Return the columns of a row from :func:`run_metrics` (NaN for a diverged run).

    Vectors become ``<name>_<i>``; the scalars of :data:`SCALARS` are their maxima.
    """
    out: dict[str, Any] = {}
    m = m or {}
    for name, size in VECTORS.items():
        v = m.get(name)
        size = size or n
        vals = [np.nan] * size if v is None else [float(x) for x in v]
        for i, x in enumerate(vals):
            out[f'{name}_{i}'] = x
    out['steady_max_err'] = _max(m.get('max_err_steady'))
    out['mean_sq_err_steady'] = (float(m['mean_sq_err_steady'])
                                 if m.get('mean_sq_err_steady') is not None else np.nan)
    out['transient_max_err'] = _max(m.get('max_err_transient'))
    out['peak_cmd'] = _max(m.get('max_cmd_after_10ms'))
    out['peak_cmd_step'] = _max(m.get('max_cmd_step'))
    out['peak_cmd_steady'] = _max(m.get('max_cmd_steady'))
    for key in ('cmd_limited_s', 'cmd_limited_until', 'firmware_limited_s'):
        out[key] = np.nan if m.get(key) is None else float(m[key])
    faults = m.get('firmware_faults')
    out['firmware_faults'] = np.nan if faults is None else float(len(faults))
    out['firmware_fault_names'] = json.dumps(faults or [])
    out['duration'] = float(m.get('duration', np.nan))
    out['final_estimates'] = json.dumps(m.get('final_estimates', {}))
    return out


def _max(v) -> float:
    return float(np.max(v)) if v is not None and len(v) else np.nan


def run_task(task: dict) -> list[dict[str, Any]]:
    """
    Run one task (a case, a chunk of seeds) as a batch; return its rows.

    Parameters
    ----------
    task : dict
        ``case`` (id), ``values`` (its overrides), ``scenario`` (loaded), ``seeds``, and
        ``series``: the rate [Hz] of the error series each row keeps (0: none).

    Returns
    -------
    list of dict
        One row per seed: the case, the seed, divergence, wall time and the metrics; with a
        series rate also ``err_series`` (|x~_j(t)| from t = 0, K x 3 floats row-major, NaN
        after a divergence), ``series_dt``, and ``sigma_min_min``, ``sigma_min_end`` (of
        :func:`sigma_min_series`: the least over the run, the last).

    """
    t0 = time.perf_counter()
    rate = float(task.get('series') or 0.0)
    res = simulate_rows(task['scenario'], task['seeds'], keep=('x_tilde', 'q') if rate else ())
    wall = (time.perf_counter() - t0) / len(task['seeds'])
    if rate:
        t = res.kept['t']
        step = max(1, int(round(1.0 / (rate * float(np.median(np.diff(t)))))))
        series = np.abs(res.kept['x_tilde'][:, ::step]).astype(np.float32)
        sigma = sigma_min_series(task['scenario'], res.kept['q'][:, ::step])
        for b, t_div in enumerate(res.t_diverged):
            if t_div is not None:                 # the batch resets a diverged row
                series[b, t[::step] >= t_div - 1e-12] = np.nan
                sigma[b, t[::step] >= t_div - 1e-12] = np.nan
    n = describe(section(task['scenario']['sim_robot'], 'robot'), 'sim_robot.robot.').n
    version = controller_version(task['scenario']['controller'])
    rows = []
    for b, seed in enumerate(task['seeds']):
        row = {'case': task['case'], 'seed': int(seed),
               'controller': task['scenario']['controller'].get('type', 'adaptive_nn'),
               'controller_version': version,
               'diverged': res.diverged[b] is not None,
               't_diverged': np.nan if res.t_diverged[b] is None else float(res.t_diverged[b]),
               'divergence': res.diverged[b] or '', 'run_alone': bool(res.single[b]),
               'wall_s': wall, 'batch_rows': len(task['seeds'])}
        row.update({f'case.{k}': json.dumps(v) for k, v in task['values'].items()})
        row.update(flatten_metrics(res.metrics[b], n))
        if rate:                          # |x~_j(t)| from t = 0, (K, 3) row-major
            row['series_dt'] = float(t[step] - t[0]) if len(t) > step else 0.0
            row['err_series'] = series[b].ravel()
            finite = sigma[b][np.isfinite(sigma[b])]
            row['sigma_min_min'] = float(finite.min()) if finite.size else np.nan
            row['sigma_min_end'] = float(finite[-1]) if finite.size else np.nan
        rows.append(row)
    return rows


def controller_version(controller: dict) -> str:
    """Return the version of the code of the section's controller (a plugin's package's)."""
    cls = controller_class(controller)
    plugin = getattr(cls, 'plugin_class', None)
    return plugin_version(plugin) if plugin is not None else __version__


def plugin_modules(specs) -> list[str]:
    """
    Return what Ray's ``runtime_env`` ``py_modules`` needs for the plugins of a study.

    A plugin from an installed distribution reaches the workers as the package does; one
    from a loose module (a file or a package on ``sys.path``) is shipped to them: its package
    directory, or the file as a package of the same name in a temporary directory.
    """
    out = []
    for spec in specs:
        cls = getattr(controller_class({'type': spec}), 'plugin_class', None)
        if cls is None or plugin_version(cls):
            continue
        top = cls.__module__.split('.')[0]
        mod = sys.modules[top]
        path = Path(mod.__file__)
        if path.name == '__init__.py':
            out.append(str(path.parent))
        else:
            pkg = Path(tempfile.mkdtemp(prefix='robot_vib_ctrl-plugin-')) / top
            pkg.mkdir()
            shutil.copy(path, pkg / '__init__.py')
            out.append(str(pkg))
    return sorted(set(out))


def sigma_min_series(scenario: dict, Q: np.ndarray) -> np.ndarray:
    """
    Return sigma_min of the datasheet Jacobian over the commanded joints, per sample.

    The controller's own model of the arm (its DH table or URDF: what J_hat starts from and
    its projection keeps it near) at the measured q: how close the posture is to a singular
    one [m/rad].

    Parameters
    ----------
    scenario : dict
        The scenario (its controller's arm, ``controller.locked_joints``).
    Q : ndarray, shape (R, K, n)
        Joint positions [rad].

    Returns
    -------
    ndarray, shape (R, K)

    """
    controller = scenario['controller']
    desc = describe(controller_robot(scenario), 'controller.robot.', kinematic=True)
    robot = Robot(desc)
    locked = set(controller.get('locked_joints') or [])
    cols = [i for i, j in enumerate(desc.joints) if j not in locked]
    out = np.full(Q.shape[:2], np.nan)
    for b in range(Q.shape[0]):
        for k in range(Q.shape[1]):
            if np.all(np.isfinite(Q[b, k])):
                out[b, k] = np.linalg.svd(robot.jacobian(Q[b, k])[:, cols],
                                          compute_uv=False)[-1]
    return out


def tasks_of(spec: StudySpec, done: set, chunk: int) -> list[dict]:
    """Return the tasks of the rows not in ``done`` ((case, seed) pairs), ``chunk`` seeds each."""
    out = []
    for case in spec.cases:
        todo = [s for s in spec.seeds if (case.id, s) not in done]
        for i in range(0, len(todo), chunk):
            out.append({'case': case.id, 'values': case.values, 'scenario': case.scenario,
                        'seeds': todo[i:i + chunk], 'series': spec.series})
    return out


# ------------------------------------------------------------------------------ the store

class StudyStore:
    """
    The rows of a study directory, written task by task (see module docstring).

    Parameters
    ----------
    root : Path
        The study directory.
    spec : StudySpec
        The study: a directory that holds another study's rows is refused.

    """

    def __init__(self, root: Path, spec: StudySpec):
        self.root, self.spec = Path(root), spec
        self.parts = self.root / 'rows'
        meta = self.root / 'study.json'
        record = study_record(spec)
        if meta.exists():
            old = json.loads(meta.read_text())
            if old.get('fingerprint') != spec.fingerprint:
                raise ValueError(f'{self.root} holds another study (its cases differ): give a '
                                 'new --out, or delete it')
            record['created'] = old.get('created', record['created'])
        self.parts.mkdir(parents=True, exist_ok=True)
        for tmp in self.parts.glob('*.tmp'):          # a part a killed study was writing
            tmp.unlink()
        _write_atomic(meta, json.dumps(record, indent=2))     # the seeds may have grown

    def rows(self) -> list[dict[str, Any]]:
        """Return every stored row, each (case, seed) once, in spec order."""
        seen, out = set(), []
        for part in sorted(self.parts.glob('part-*.parquet')):
            for row in pq.read_table(part).to_pylist():
                key = (row['case'], row['seed'])
                if key not in seen:
                    seen.add(key)
                    out.append(row)
        order = {(c.id, s): i for i, (c, s) in
                 enumerate((c, s) for c in self.spec.cases for s in self.spec.seeds)}
        return sorted((r for r in out if (r['case'], r['seed']) in order),
                      key=lambda r: order[(r['case'], r['seed'])])

    def done(self) -> set:
        """Return the (case, seed) pairs already stored."""
        return {(r['case'], r['seed']) for r in self.rows()}

    def add(self, rows: list[dict[str, Any]]) -> None:
        """Store the rows of one task (one new part); StudyStopped if it cannot be written."""
        if not rows:
            return
        name = f'part-{time.time_ns()}-{os.getpid()}.parquet'
        _write_parquet(rows, self.parts / name)

    def finish(self) -> Path:
        """Write ``rows.parquet`` (every row) and return it."""
        out = self.root / 'rows.parquet'
        _write_parquet(self.rows(), out)
        return out


def _write_parquet(rows: list[dict[str, Any]], path: Path) -> None:
    """Write rows to ``path`` whole or not at all (a temporary name, then renamed)."""
    tmp = path.with_name(path.name + '.tmp')
    table = pa.Table.from_pylist(rows)
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise StudyStopped(f'cannot write {path}: {os_error_reason(exc)}') from exc


def _write_atomic(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + '.tmp')
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise StudyStopped(f'cannot write {path}: {os_error_reason(exc)}') from exc


def study_record(spec: StudySpec) -> dict[str, Any]:
    """Return what ``study.json`` holds: the spec, the versions, the machine."""
    versions = {}
    for name in DEPENDENCIES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = None
    return {'spec': spec.raw, 'fingerprint': spec.fingerprint,
            'cases': [{'id': c.id, 'values': c.values} for c in spec.cases],
            'robot_vib_ctrl': __version__, 'dependencies': versions,
            'machine': {'platform': platform.platform(), 'python': platform.python_version(),
                        'processor': platform.processor(), 'cpus': os.cpu_count()},
            'created': _dt.datetime.now(_dt.timezone.utc).isoformat(timespec='seconds')}


# ---------------------------------------------------------------------------- executors

def run_local(tasks: list[dict], workers: int) -> Iterable[list[dict]]:
    """
    Run tasks on a pool of local processes; yield each task's rows as it ends.

    A worker process that dies (killed, out of memory) stops the run: StudyStopped.
    """
    if workers <= 1 or len(tasks) <= 1:
        for task in tasks:
            yield run_task(task)
        return
    ctx = multiprocessing.get_context('spawn')
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(run_task, t) for t in tasks]
        try:
            for f in as_completed(futures):
                try:
                    rows = f.result()
                except BrokenProcessPool as exc:        # every future fails alike
                    raise StudyStopped(f'a local worker process died ({exc})') from None
                yield rows
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def describe_task(task: dict) -> str:
    """Return a task in a few words: ``case X, seeds 0, 1, 2``."""
    seeds = [str(s) for s in task['seeds']]
    return (f'case {task["case"]}, seed{"s" if len(seeds) > 1 else ""} '
            + ', '.join(seeds[:5]) + (f' ... ({len(seeds)})' if len(seeds) > 5 else ''))


def start_ray(address: str, workers: int | None = None, py_modules=()) -> None:
    """
    Connect to Ray: ``local`` starts an instance of this machine's own, else ``address``.

    The local instance binds every server to 127.0.0.1, with the dashboard and usage
    statistics off: no traffic leaves the loopback interface.  Its node IP is 127.0.0.1
    (``_node_ip_address``), which Ray keeps only as a single-machine instance
    (:data:`RAY_SINGLE_MACHINE` = 0, read when ray is first imported: this module sets it).
    Were ray imported before it, the instance would take the machine's routable address: it
    is refused (RuntimeError) before anything starts.  It is always a new instance, never one
    already running on the machine (``RAY_ADDRESS``, a ``ray start`` cluster).  ``py_modules``
    (:func:`plugin_modules`) reach every worker through the job's ``runtime_env``.
    """
    env = {'py_modules': list(py_modules)} if py_modules else None
    os.environ.setdefault('RAY_USAGE_STATS_ENABLED', '0')
    if address == 'local':
        os.environ[RAY_SINGLE_MACHINE] = '0'      # the processes Ray starts read it at import
    import ray
    if ray.is_initialized():
        return
    if address != 'local':
        ray.init(address=address, log_to_driver=False, runtime_env=env)
        return
    ip = ray.util.get_node_ip_address()          # the node IP a new instance would take
    if ip != LOOPBACK:
        raise RuntimeError(f'a local Ray instance would bind to {ip}, not {LOOPBACK}: ray was '
                           f'imported before {RAY_SINGLE_MACHINE}=0 was set; set it in the '
                           'environment (or import robot_vib_ctrl.study.engine first)')
    ray.init(address='local', num_cpus=workers or os.cpu_count(), include_dashboard=False,
             _node_ip_address=LOOPBACK, log_to_driver=False, configure_logging=False,
             runtime_env=env)          # 'local': a new instance, never another one running here
    ips = {n['NodeManagerAddress'] for n in ray.nodes()}
    if ips != {LOOPBACK}:                                 # not reached: checked above
        ray.shutdown()
        raise RuntimeError(f'the local Ray instance took the node IP {ips}, not {LOOPBACK}')


def ray_task(function: Callable):
    """
    Return ``function`` as a Ray task of one CPU that Ray runs again after a system failure.

    A task whose worker process or node dies runs again, up to :data:`RAY_RETRIES` times
    (``max_retries``); the task's own exceptions (a ValueError of a bad scenario, a plugin's
    error) are not retried (``retry_exceptions=False``: Ray retries application errors only
    when asked to, for all or for a list of exception types).
    """
    import ray
    return ray.remote(num_cpus=1, max_retries=RAY_RETRIES, retry_exceptions=False)(function)


def ray_get(ref, what: str):
    """
    Return the result of a Ray task; StudyStopped if a system failure lost it.

    The task's own error is raised as Ray gives it (a RayTaskError that is also an instance
    of the task's exception).  ``what`` names the task in the message.
    """
    import ray
    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError:
        raise
    except ray.exceptions.RayError as exc:
        first = (str(exc).strip().splitlines() or [''])[0][:200]
        runs = RAY_RETRIES + 1
        raise StudyStopped(f'Ray lost {what} after {runs} attempt{"s" * (runs > 1)} '
                           f'({type(exc).__name__}: {first})') from exc


def run_ray(tasks: list[dict]) -> Iterable[list[dict]]:
    """
    Run tasks on Ray (:func:`start_ray` first); yield each task's rows as it ends.

    Each task's rows are yielded once, however often Ray ran it (:func:`ray_task`); a task
    lost to repeated worker or node failures stops the run: StudyStopped.
    """
    import ray
    remote = ray_task(run_task)
    refs = {remote.remote(t): t for t in tasks}
    pending = list(refs)
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray_get(ready[0], describe_task(refs[ready[0]]))
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise


def run_study(spec: StudySpec, out: Path, *, address: str | None = None,
              workers: int | None = None, chunk: int = 25,
              progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """
    Run (or resume) a study into ``out``; return its rows.

    Parameters
    ----------
    spec : StudySpec
        The study.
    out : Path
        The study directory (created; resumed if it holds rows of this study).
    address : str, optional
        None: local processes; ``local``: a Ray instance of this machine's own; ``auto`` or
        ``ray://host:port``: a Ray cluster.
    workers : int, optional
        Local processes (default: every core).
    chunk : int
        Seeds per task (one batch).
    progress : callable, optional
        ``progress(rows_done, rows_total)`` after each task.

    Returns
    -------
    list of dict

    """
    if chunk < 1:
        raise ValueError(f'--chunk must be >= 1, got {chunk}')
    store = StudyStore(out, spec)
    done = store.done()
    total = len(spec.cases) * len(spec.seeds)
    tasks = tasks_of(spec, done, chunk)
    count = len(done)
    if progress:
        progress(count, total)
    workers = workers or os.cpu_count() or 1
    if address is None:
        results = run_local(tasks, workers)
    else:
        start_ray(address, workers, plugin_modules(
            {c.scenario['controller'].get('type', 'adaptive_nn') for c in spec.cases}))
        results = run_ray(tasks)
    try:
        for rows in results:
            store.add(rows)
            count += len(rows)
            if progress:
                progress(count, total)
        store.finish()
    except StudyStopped as exc:
        results.close()                     # the tasks not yet run are cancelled
        raise StudyStopped(f'{exc}; {len(store.done())} of {total} rows are kept in '
                           f'{store.parts}: run the same command again to go on (only the '
                           'missing rows run)') from exc
    return store.rows()
