"""
Start the ROS nodes of a scenario as separate processes, without ``ros2 launch``.

:func:`launch` writes one parameter file, starts ``sim_robot``, ``reference``, ``controller``
(and the ``recorder``) with ``python -m robot_vib_ctrl.ros.<node>``, each in its own session,
output to ``<logdir>/<node>.log``, with ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and the
given ``ROS_DOMAIN_ID``.  In lockstep the sim exits by itself after ``duration`` simulated
seconds and the recorder once it has everything; the others are then stopped by pid (SIGINT,
SIGKILL after ``stop_timeout``).  Every child is stopped on any error or timeout: the loop's
nodes first, then the recorder, so it still gets what they said last (the sim's last tick
statistics, the robot mode).  The sim writes its statistics to ``<logdir>/sim_robot.json`` and
the children's pids go to ``<logdir>/pids.json``.
"""

from dataclasses import dataclass, field
import json
import os
from pathlib import Path
import re
import signal
import subprocess
import sys
import time

import yaml

from .. import topics as T

ROOT = Path(__file__).resolve().parents[2]
#: the sim's watchdog in launched lockstep runs [s]: there a wait is the machine's speed, not a
#: lost controller, and nothing moves while the robot waits (its simulation time stands still),
#: so a long watchdog costs only how soon a dead controller is noticed.  Margin against the
#: longest command wait measured in the 25 s main job (docs/interfaces.md, Speed)
LOCKSTEP_WATCHDOG = 5.0
NODES = ('sim_robot', 'reference', 'controller')
#: arguments of a launch, ``name: (default, description)``: ``robot_vib_ctrl ros`` and
#: launch/lockstep.launch.py both take them from here ('' = the scenario's or the launcher's)
LAUNCH_ARGUMENTS = {
    'scenario': ('ros', 'shipped scenario name (paper, ros, tuned, compare15) or a YAML path'),
    'overrides': ('', 'section.key=value overrides, separated by spaces'),
    'mode': ('lockstep', 'lockstep or realtime'),
    'duration': ('', "simulated seconds ('': the scenario's run.duration)"),
    'reference': ('topics', 'topics (the reference node) or internal (in the controller)'),
    'record': ('', "run directory to record into ('': no recorder)"),
    'watchdog_timeout': ('', "the sim's command watchdog [s] ('': 5 s in lockstep, the "
                         "node's 0.05 s in realtime)"),
}
#: default SCHED_FIFO priority of the loop's nodes in realtime mode (ros2_control uses 50 for
#: its control thread; below it, so a real controller manager on the machine wins)
REALTIME_PRIORITY = 40
#: how long a launch waits for the robot's protective stop after a loop node died [s]
#: (the watchdog, 5 s in lockstep, plus the stop ramp, with margin)
FAULT_GRACE = 10.0
_RTF = re.compile(r'real-time factor ([0-9.]+)')
_PROGRESS = re.compile(r'progress: t=([0-9.]+) s')
_WAITS = re.compile(r'tick 0 waits for: ([^\n]*)')
_LIVE = re.compile(r'live view: [^\n]*')


@dataclass
class LaunchResult:
    """Outcome of :func:`launch`."""

    returncodes: dict              # node -> exit status (negative: killed by that signal)
    logdir: Path
    run_dir: Path | None           # recorder output (None without recording)
    wall_time: float               # from the first start to the last exit [s]
    real_time_factor: float | None  # simulated / wall time of the lockstep loop (sim's report)
    killed: list = field(default_factory=list)   # nodes that needed SIGKILL
    stopped: list = field(default_factory=list)  # nodes the launcher stopped (still running)
    timed_out: bool = False
    robot: dict = field(default_factory=dict)    # the sim's statistics (robot_mode, faults...)

    @property
    def ok(self) -> bool:
        """Every node exited with status 0 and nothing timed out."""
        return not self.timed_out and all(c == 0 for c in self.returncodes.values())

    def log(self, node: str) -> str:
        """Return the output of a node."""
        return (self.logdir / f'{node}.log').read_text(errors='replace')


def node_env(domain_id: int, logdir: Path, base: dict | None = None) -> dict:
    """
    Return the environment of a child: loopback discovery, its domain, ROS logs under logdir.

    ``PYTHONPATH`` holds the package's tree and the current directory (a plugin's module).
    """
    if not 0 <= int(domain_id) <= 232:
        raise ValueError(f'ROS_DOMAIN_ID must be in 0..232, got {domain_id}')
    env = dict(os.environ if base is None else base)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    env['ROS_DOMAIN_ID'] = str(int(domain_id))
    env['ROS_LOG_DIR'] = str(logdir / 'ros_log')
    env['PYTHONUNBUFFERED'] = '1'
    # the package's own tree, then where the user runs from (a controller plugin named as
    # module:Class is found there, as python -m would find it), then theirs
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT), os.getcwd()] + [
        p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p])
    return env


def node_names(record: bool, reference: str) -> tuple[str, ...]:
    """Return the nodes of a launch, the recorder first (it must listen before tick 0)."""
    return (('recorder',) if record else ()) + tuple(
        n for n in NODES if not (n == 'reference' and reference == 'internal'))


def write_params(path: Path, scenario: str, overrides: list[str], duration: float, *,
                 mode: str = 'lockstep', record_dir: Path | None = None,
                 ground_truth: bool = False, adaptive_state: bool | None = None,
                 reference: str = 'topics', node_params: dict | None = None,
                 priority: int = 0, sim_stats: Path | None = None) -> Path:
    """
    Write the parameter file of all nodes (``node: ros__parameters:`` blocks).

    ``priority`` is the ``realtime_priority`` of the loop's nodes (not the recorder's);
    ``node_params`` adds ``{node: {parameter: value}}``; ``adaptive_state`` (record the
    controller's estimates) defaults to whether the scenario's controller has any.
    """
    if adaptive_state is None:
        # imported here: the command line imports this module for its arguments, and the
        # controllers load numba
        from ..core import controller_class, load_scenario
        adaptive_state = controller_class(
            load_scenario(scenario, list(overrides))['controller']).has_estimates
    def common(**extra):
        p = {'scenario': scenario, 'mode': mode}
        if priority:
            p['realtime_priority'] = int(priority)
        if overrides:          # an empty YAML list has no type for the ROS parser
            p['overrides'] = list(overrides)     # a copy each: the ROS parser rejects aliases
        return {'ros__parameters': dict(p, **extra)}
    params = {
        'sim_robot': common(duration=float(duration), min_subscribers=2 if record_dir else 1,
                            publish_ground_truth=bool(ground_truth),
                            wait_for_clock_subscriber=reference != 'internal',
                            **({'watchdog_timeout': LOCKSTEP_WATCHDOG} if mode == 'lockstep'
                               else {}),
                            **({'stats_file': str(sim_stats)} if sim_stats else {})),
        'reference': common(),
        'controller': common(reference=reference),
    }
    if record_dir is not None:
        topics = [T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.XD_DES, T.COMMANDS, T.ROBOT_MODE]
        if adaptive_state:
            topics.append(T.ADAPTIVE_STATE)
        if ground_truth:
            topics += [T.GT_EE_POSITION, T.GT_BASE_ACCELERATION]
        if mode == 'realtime':
            topics.append(T.TICK_STATS)
        run = {k: v for k, v in common()['ros__parameters'].items()
               if k not in ('mode', 'realtime_priority')}
        if priority:                      # realtime: just below the loop, above the rest
            run['realtime_priority'] = max(1, priority - 10)
        params['recorder'] = {'ros__parameters': dict(
            run, output=str(record_dir), topics=topics, stop_after=float(duration),
            lockstep=mode == 'lockstep', wait_for=[T.ROBOT_MODE])}
    for node, extra in (node_params or {}).items():
        params.setdefault(node, {'ros__parameters': {}})['ros__parameters'].update(extra)
    path.write_text(yaml.safe_dump(params, sort_keys=False))
    return path


def scenario_duration(scenario: str, overrides) -> float:
    """Return the scenario's ``run.duration`` [s] (with its overrides)."""
    from ..core import load_scenario, run_settings
    return run_settings(load_scenario(scenario, list(overrides or []))['run'])['duration']


def checked_scenario(scenario: str, overrides, duration: float) -> dict:
    """
    Return the loaded scenario, or raise ValueError if ROS cannot run it as asked.

    ROS cannot run a continuous-mode scenario, nor a duration that is not > 0; the check
    comes before any process starts.
    """
    from ..core import load_scenario, run_settings
    loaded = load_scenario(scenario, list(overrides or []))
    if run_settings(loaded['run'])['mode'] != 'sampled':
        raise ValueError(f"run.mode {loaded['run']['mode']} of {scenario!r} cannot run over "
                         'ROS: a robot over ROS is sampled. Use a sampled scenario (e.g. ros), '
                         'or --set run.mode=sampled --set run.control_rate=<Hz>')
    if not duration > 0:
        raise ValueError(f'--duration must be > 0 simulated seconds, got {duration}')
    return loaded


def _sim_progress(log: Path) -> tuple[float | None, str]:
    """
    Return the simulation time the sim reached, and what it waits for before tick 0.

    The time is that of the last ``progress: t=...`` line, 0 after ``tick 0``, None before
    it; the text is its last ``tick 0 waits for: ...`` line ('' if none).
    """
    tail = _log_tail(log, 4096)
    if tail is None:
        return None, ''
    found = _PROGRESS.findall(tail)
    if found:
        return float(found[-1]), ''
    if 'peers connected: tick 0' in tail:
        return 0.0, ''
    waits = _WAITS.findall(tail)
    return None, waits[-1] if waits else ''


def _await_protective_stop(sim: subprocess.Popen, log: Path, timeout: float) -> bool:
    """
    Wait until the sim logs its protective stop (FAULT, brakes engaged) or exits.

    A node of the loop died: a real arm would notice by its watchdog and stop, whatever
    the host does next, so the launcher lets the robot do that before it stops the robot
    (the report then gives the robot's fault, not a race between two processes).  Return
    whether the stop was seen within ``timeout`` [s].
    """
    deadline = time.monotonic() + max(0.0, timeout)
    while time.monotonic() < deadline and sim.poll() is None:
        if T.FAULT_HOLD_TEXT in (_log_tail(log, 8192) or ''):
            return True
        time.sleep(0.05)                               # polling a log file, not discovery
    return False


def _log_tail(log: Path, size: int) -> str | None:
    """Return the last ``size`` bytes of a node's log as text (None if it is not there)."""
    try:
        with open(log, 'rb') as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - size))
            return f.read().decode(errors='replace')
    except FileNotFoundError:
        return None


def _starting(elapsed: float, waits: str) -> str:
    """Return the progress bar's text before tick 0."""
    text = f'starting the nodes ({elapsed:.0f} s'
    if waits:
        text += f'; tick 0 waits for: {waits}'
    elif elapsed > 5.0:
        text += '; the first run on a machine compiles the numerical kernels'
    return text + ')'


def start_node(name: str, params: Path, logdir: Path, env: dict,
               python: str = sys.executable) -> subprocess.Popen:
    """
    Start node ``name`` (``python -m robot_vib_ctrl.ros.<name>_node``) with a parameter file.

    Its own session (a signal to the launcher's group does not reach it; it is stopped by
    pid), output to ``logdir/<name>.log``, no standard input.
    """
    with open(logdir / f'{name}.log', 'wb') as out:
        return subprocess.Popen(
            [python, '-m', f'robot_vib_ctrl.ros.{name}_node', '--ros-args', '--params-file',
             str(params)], stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            env=env, cwd=str(logdir), start_new_session=True)


def stop_processes(procs: dict, names, timeout: float, stopped: list | None = None) -> list:
    """
    Send SIGINT to the named running children, SIGKILL to those alive after ``timeout``.

    Each is waited for (reaped).  The children signalled are appended to ``stopped``; return
    the names that needed SIGKILL.
    """
    alive = [n for n in names if procs[n].poll() is None]
    if stopped is not None:
        stopped += alive
    for n in alive:
        procs[n].send_signal(signal.SIGINT)
    deadline = time.monotonic() + timeout
    killed = []
    for n in alive:
        try:
            procs[n].wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            procs[n].kill()
            procs[n].wait()
            killed.append(n)
    return killed


def launch(scenario: str = 'ros', overrides: list[str] | None = None, duration: float = 2.0,
           env_domain_id: int = 150, logdir: str | Path = 'ros_logs', *,
           mode: str = 'lockstep', record: bool = True, ground_truth: bool = False,
           timeout: float | None = None, stop_timeout: float = 5.0,
           reference: str = 'topics', node_params: dict | None = None,
           python: str = sys.executable, progress=None, priority: int = 0,
           on_live=None) -> LaunchResult:
    """
    Run a scenario over ROS with one process per node; return when it is over.

    Parameters
    ----------
    scenario, overrides : str, list of str
        As :func:`robot_vib_ctrl.core.load_scenario` (every node reads its section).
    duration : float
        Simulated seconds; the sim publishes ticks 0..round(duration/period) and exits.
    env_domain_id : int
        ROS_DOMAIN_ID of every child (discovery stays on loopback).
    logdir : path
        Created if missing: ``params.yaml``, ``<node>.log`` and the run directory ``run/``.
    mode : str
        'lockstep' or 'realtime'.
    record : bool
        Also start the recorder (writes ``<logdir>/run``).
    ground_truth : bool
        The sim also publishes ground truth on ``/sim_robot/ground_truth/*`` (never seen by a
        controller); the recorder, if started, records it.
    timeout : float, optional
        Wall-clock limit of the whole run [s]; default 60 s + 20 x duration.
    stop_timeout : float
        Grace between SIGINT and SIGKILL [s].
    reference : str
        'topics': run the reference node; 'internal': the controller evaluates the reference
        itself (no reference node).
    node_params : dict, optional
        Extra parameters ``{node: {name: value}}`` (e.g. the sim's ``stats_file``).
    priority : int
        Realtime mode only: SCHED_FIFO priority of sim_robot, controller and reference (the
        recorder 10 below; 0: normal scheduling; the nodes' ``realtime_priority``).
    python : str
        The Python interpreter every node runs with (``python -m robot_vib_ctrl.ros.<node>``);
        default the current one (``sys.executable``).
    progress : callable, optional
        ``progress(t_sim, duration)``, called while the run goes on with the simulation time
        of the sim's latest progress line (one per simulated second).
    on_live : callable, optional
        ``on_live(text)``, called once with the recorder's ``live view: <url> ...`` line
        (when its ``live`` parameter is set, through ``node_params``).

    """
    if priority and mode != 'realtime':
        raise ValueError('a realtime priority only applies to realtime mode: lockstep runs as '
                         'fast as the CPU allows, at SCHED_FIFO it would starve the recorder')
    logdir = Path(logdir).resolve()
    logdir.mkdir(parents=True, exist_ok=True)
    if Path(str(scenario)).is_file():
        scenario = str(Path(scenario).resolve())
    run_dir = logdir / 'run' if record else None
    if run_dir is not None and run_dir.is_dir() and any(run_dir.iterdir()):
        raise ValueError(f'{run_dir} already holds a run: give a new logdir')
    from ..core import controller_class
    kind = controller_class(checked_scenario(scenario, overrides, duration)['controller'])
    sim_stats = logdir / 'sim_robot.json'
    sim_stats.unlink(missing_ok=True)
    params = write_params(logdir / 'params.yaml', str(scenario), list(overrides or []),
                          duration, mode=mode, record_dir=run_dir, ground_truth=ground_truth,
                          adaptive_state=kind.has_estimates, reference=reference,
                          node_params=node_params, priority=priority, sim_stats=sim_stats)
    env = node_env(env_domain_id, logdir)
    names = node_names(record, reference)
    timeout = 60.0 + 20.0 * duration if timeout is None else timeout
    procs: dict[str, subprocess.Popen] = {}
    killed, stopped, timed_out = [], [], False
    t0 = time.monotonic()
    try:
        for name in names:
            procs[name] = start_node(name, params, logdir, env, python)
        (logdir / 'pids.json').write_text(json.dumps({n: p.pid for n, p in procs.items()}))
        deadline = t0 + timeout
        # the run is over when the sim (and the recorder) have exited by themselves
        finishers = ['sim_robot'] + (['recorder'] if record else [])
        while time.monotonic() < deadline:
            codes = {n: p.poll() for n, p in procs.items()}
            if any(c not in (None, 0) for c in codes.values()):
                if codes['sim_robot'] is None:         # the robot stops on its own first
                    _await_protective_stop(procs['sim_robot'], logdir / 'sim_robot.log',
                                           min(FAULT_GRACE, deadline - time.monotonic()))
                break                                  # a node failed: stop the others
            if all(codes[n] is not None for n in finishers):
                break
            if on_live is not None and 'recorder' in procs:
                line = _live_line(logdir / 'recorder.log')
                if line:
                    on_live(line)
                    on_live = None
            if progress is not None:
                t_sim, waits = _sim_progress(logdir / 'sim_robot.log')
                if t_sim is not None:
                    progress(t_sim, duration)
                elif hasattr(progress, 'status'):
                    progress.status(_starting(time.monotonic() - t0, waits))
            time.sleep(0.05)                           # polling process exit, not discovery
        else:
            timed_out = True
    finally:
        # the loop first: the recorder still takes what they say last (tick stats, mode)
        killed = stop_processes(procs, [n for n in procs if n != 'recorder'], stop_timeout,
                                stopped)
        killed += stop_processes(procs, [n for n in procs if n == 'recorder'], stop_timeout,
                                 stopped)
    wall = time.monotonic() - t0
    match = _RTF.findall((logdir / 'sim_robot.log').read_text(errors='replace'))
    try:
        robot = json.loads(sim_stats.read_text())
    except (FileNotFoundError, ValueError):
        robot = {}
    return LaunchResult(returncodes={n: p.returncode for n, p in procs.items()},
                        logdir=logdir, run_dir=run_dir, wall_time=wall,
                        real_time_factor=float(match[-1]) if match else None,
                        killed=killed, stopped=stopped, timed_out=timed_out, robot=robot)


def _live_line(log: Path) -> str:
    """Return the recorder's ``live view: ...`` line ('' while it has not logged it)."""
    try:
        text = log.read_text(errors='replace')
    except FileNotFoundError:
        return ''
    match = _LIVE.search(text)
    return match.group(0) if match else ''


def exit_text(code: int | None) -> str:
    """``0``, ``1``, ``-9 (SIGKILL)``; ``None``: still running."""
    if code is None:
        return 'none (still running)'
    if code < 0:
        try:
            return f'{code} ({signal.Signals(-code).name})'
        except ValueError:
            pass
    return str(code)


def failure_report(res: LaunchResult) -> str:
    """
    Describe what went wrong in a launch, for a person.

    The report names the node(s) that died or failed with their exit status and last log
    lines, the robot's mode and faults, and the run file.
    """
    lines = ['', 'the run did not complete:']
    if res.timed_out:
        lines.append(f'  timed out after {res.wall_time:.1f} s of wall time')
    for name, code in res.returncodes.items():
        if code not in (0, None) and name not in res.stopped:      # it ended by itself
            lines.append(f'  {name} exited with {exit_text(code)}; its last log lines '
                         f'({res.logdir / (name + ".log")}):')
            lines += ['      ' + line for line in res.log(name).splitlines()[-4:]]
    robot = res.robot
    if robot:
        mode = robot.get('robot_mode', '?')
        lines.append(f'  robot mode at the end: {mode}')
        for fault in robot.get('faults', []):
            lines.append(f'  robot fault: {fault}')
        if robot.get('rejected_total'):
            lines.append(f'  rejected commands: {robot["rejected"]}')
    else:
        lines.append('  the robot wrote no statistics (it did not start, or was killed)')
    if res.run_dir is not None:
        recorder = res.returncodes.get('recorder')
        lines.append(f'  run file: {res.run_dir} (recorder exit {exit_text(recorder)})')
        out = res.run_dir.with_name(res.run_dir.name + '-recovered')
        lines.append(f'  if it does not open: robot_vib_ctrl recover {res.run_dir} --out {out}')
        lines.append(f'  to look at it:       robot_vib_ctrl report {res.run_dir}')
    return '\n'.join(lines)
