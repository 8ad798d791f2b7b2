"""
Command line of robot_vib_ctrl (``robot_vib_ctrl <command>`` or ``python -m robot_vib_ctrl``).

Commands: ``run`` (a scenario offline, recorded to a run file, metrics printed), ``ros`` (the
same over ROS 2, one process per node), ``report`` (metrics and figures of run files),
``recover`` (salvage a killed recording), ``reproduce`` (the Sec. V.1 tables), ``study``
(seeds x parameter sets, batched), ``tune`` (gains by Optuna), ``params`` (the parameter
schema) and ``urdf``.
"""

import argparse
import json
import math
import os
from pathlib import Path
import sys
import time

from .progress import count_bar, progress_bar


def _int_at_least(low: int, text: str) -> int:
    """Return ``text`` as an integer >= ``low``; argparse's error otherwise."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer >= {low}, got {text!r}') from None
    if value < low:
        raise argparse.ArgumentTypeError(f'must be an integer >= {low}, got {value}')
    return value


def seed(text: str) -> int:
    """Argparse type of ``--seed``: an integer >= 0 (numpy's SeedSequence takes no other)."""
    return _int_at_least(0, text)


def positive_int(text: str) -> int:
    """Argparse type: an integer >= 1."""
    return _int_at_least(1, text)


def cmd_run(args) -> int:
    """Run a scenario offline and print its metrics."""
    from .core import load_scenario
    from .metrics import format_metrics
    from .offline import run_scenario
    overrides = controller_overrides(args)
    load_scenario(args.config, overrides)            # a bad parameter: before the progress bar
    bar, update = progress_bar(f'{args.config}') if not args.quiet else (None, None)
    t0 = time.perf_counter()
    try:
        result, metrics, out = run_scenario(args.config, overrides, seed=args.seed, out=args.out,
                                            record=not args.no_record,
                                            ground_truth=not args.no_ground_truth,
                                            overwrite=args.overwrite, progress=update)
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - t0
    metrics['wall_time'] = wall
    metrics['real_time_factor'] = metrics['duration'] / wall
    print(format_metrics(metrics))
    print(f'{"wall time":<30}{wall:.2f} s ({metrics["real_time_factor"]:.2f}x real time)')
    if out is not None:
        print(f'{"run file":<30}{out}')
    if args.json:
        with open(args.json, 'w') as f:
            json.dump(metrics, f, indent=2)
    return 0


def cmd_reproduce(args) -> int:
    """Run the Sec. V.1 reproduction and print Markdown tables."""
    from .analysis.reproduce import main as reproduce
    return reproduce(args)


def cmd_report(args) -> int:
    """Write a report directory from run files."""
    from .analysis.report import main as report
    return report(args)


def cmd_recover(args) -> int:
    """Salvage the complete chunks of a killed recording into a new run."""
    from .recording import recover, RunFileError
    try:
        rep = recover(args.run, args.out, overwrite=args.overwrite)
    except RunFileError as exc:
        print(f'robot_vib_ctrl recover: error: {exc}', file=sys.stderr)
        return 2
    state = 'complete file, nothing lost' if rep.complete else f'stopped at: {rep.reason}'
    print(f'recovered {rep.messages} messages into {rep.output} ({state})')
    for topic, n in sorted(rep.per_topic.items()):
        print(f'  {topic:<48}{n}')
    return 0


def cmd_urdf(args) -> int:
    """Print the URDF of a scenario's robot."""
    from .core import describe, load_scenario, robot_description, section
    sc = load_scenario(args.config, list(args.set or []))
    sys.stdout.write(robot_description(describe(section(sc['sim_robot'], 'robot'),
                                                'sim_robot.robot.')))
    return 0


def cmd_study(args) -> int:
    """Run (or resume) a study: rows to Parquet, the summary printed and written, figures."""
    from .study.engine import run_study
    from .study.spec import load_spec
    spec = load_spec(args.spec, controller_overrides(args))   # a bad spec: before anything
    out = Path(args.out or Path('studies') / Path(args.spec).stem)
    total = len(spec.cases) * len(spec.seeds)
    print(f'study {args.spec}: {len(spec.cases)} cases x {len(spec.seeds)} seeds = {total} '
          f'runs -> {out}', file=sys.stderr)
    with count_bar(total, 'run', 'study', args.quiet) as progress:
        rows = run_study(spec, out, address=args.address, workers=args.workers,
                         chunk=args.chunk, progress=progress)
    from .analysis.study_plots import write_study_report
    from .study.summary import markdown
    summary = write_study_report(rows, spec, out, figures=not args.no_figures)
    print(markdown(summary))
    print(f'rows: {out / "rows.parquet"}; summary: {out / "summary.md"}')
    return 0


def cmd_tune(args) -> int:
    """Tune controller gains with Optuna; write the best scenario, the Pareto front, held-out."""
    from .analysis.study_plots import pareto_figure, plt
    from .core import load_scenario
    from .study.engine import run_local, run_ray, SCALARS, study_record, tasks_of
    from .study.spec import Case, StudySpec
    from .study.summary import describe, markdown, summarize
    from .study.tune import best_scenario, best_trial, feasible, load_tune_spec, pareto, tune
    spec = load_tune_spec(args.spec, controller_overrides(args))   # before anything is made
    out = Path(args.out or Path('tuning') / Path(args.spec).stem)
    print(f'tune {args.spec}: {len(spec.params)} gains, {spec.trials} trials x '
          f'{len(spec.train)} training seeds ({spec.sampler}) -> {out}', file=sys.stderr)
    with count_bar(spec.trials, 'trial', 'tune', args.quiet) as progress:
        study = tune(spec, out, workers=args.workers or 1, address=args.address,
                     progress=progress)
    trials = [t for t in study.trials if t.state.name == 'COMPLETE']
    best = best_trial(study)
    metric = spec.pareto
    front = pareto(study, metric)
    points = [{'number': t.number, 'err': t.user_attrs.get('mean_steady_max_err'),
               'peak': t.user_attrs.get(f'max_{metric}', math.nan), 'feasible': feasible(t)}
              for t in trials if not t.user_attrs.get('diverged', 1)]
    fig = pareto_figure(points, [t.number for t in front], best.number if best else None,
                        spec.constraints.get(metric),
                        f'max over training seeds of {metric}:\n{SCALARS[metric]}')
    fig.savefig(out / 'pareto.png', dpi=110)
    plt.close(fig)
    lines = [f'| trial | mean steady max err [m] | max {metric} | feasible | gains |',
             '|---|---|---|---|---|']
    lines += [f'| {t.number} | {t.user_attrs["mean_steady_max_err"]:.4g} | '
              f'{t.user_attrs[f"max_{metric}"]:.4g} | {"yes" if feasible(t) else "no"} | '
              + ', '.join(f'{k}={v:.4g}' for k, v in t.params.items()) + ' |' for t in front]
    (out / 'pareto.md').write_text(
        f'# Pareto front: steady error against {metric}\n\n{metric}: {SCALARS[metric]}. '
        'Candidates: the trials that pass every constraint except one on this metric.\n\n'
        + '\n'.join(lines) + '\n')
    record = {'spec': spec.raw, 'trials': len(trials),
              'feasible': sum(feasible(t) for t in trials)}
    if best is None:
        (out / 'tune.json').write_text(json.dumps(record, indent=2))
        print(f'no feasible trial in {len(trials)}: see {out / "pareto.md"}')
        return 1
    (out / 'best.yaml').write_text(best_scenario(spec, best.params))
    sc = load_scenario(out / 'best.yaml')           # what run and ros will read
    sc.pop('_source', None)
    held = StudySpec(str(out / 'best.yaml'), [], spec.test,
                     [Case('best', dict(best.params), sc)], [], {})
    tasks = tasks_of(held, set(), 25)              # Ray is started already with --address
    chunks = run_local(tasks, args.workers or 1) if args.address is None else run_ray(tasks)
    rows = [r for rs in chunks for r in rs]
    summary = summarize(rows, ['best'])
    record.update(best={'trial': best.number, 'params': best.params, 'objective': best.value},
                  heldout={'seeds': spec.test, 'summary': summary['cases']['best'],
                           'method': summary['method']},
                  versions=study_record(held)['dependencies'])
    (out / 'tune.json').write_text(json.dumps(record, indent=2))
    print(f'best trial {best.number} of {len(trials)} ({record["feasible"]} feasible): '
          + ', '.join(f'{k}={v:.4g}' for k, v in best.params.items()))
    print(f'training objective ({spec.objective}, mean over {len(spec.train)} seeds): '
          f'{best.value:.4g}')
    d = describe([r[spec.objective] for r in rows if not r['diverged']])
    print(f'held-out seeds ({len(spec.test)}): {spec.objective} mean {d["mean"]:.4g}, 95 % CI '
          f'[{d["ci95"][0]:.4g}, {d["ci95"][1]:.4g}]')
    (out / 'heldout.md').write_text('# The best configuration on held-out seeds\n\n'
                                    + markdown(summary))
    print(f'scenario: {out / "best.yaml"}; Pareto front: {out / "pareto.md"}, '
          f'{out / "pareto.png"}; held out: {out / "heldout.md"}')
    return 0


def cmd_bound(args) -> int:
    """Evaluate the bound (28) for each case of a finished study, beside its Monte Carlo value."""
    import pyarrow.parquet as pq

    from .analysis.bound import bound_28, measured_alpha
    from .study.spec import load_spec
    from .study.summary import describe
    spec = load_spec(args.spec)
    out = Path(args.out or Path('studies') / Path(args.spec).stem)
    rows_file = out / 'rows.parquet'
    if not rows_file.is_file():
        raise FileNotFoundError(f'{rows_file}: run the study first (robot_vib_ctrl study '
                                f'{args.spec} --out {out})')
    rows = pq.read_table(rows_file).to_pylist()
    lines = ['| case | alpha [(m/s^2)^2] | rho2 (beta = Theta = 0) | rho3 (binding) | bound (28) '
             '[m^2] | Monte Carlo E\\|x~\\|^2, last 10 s [m^2] (95 % CI, n) | holds | '
             'margin |',
             '|---|---|---|---|---|---|---|---|']
    record = {}
    for case in spec.cases:
        mine = [r for r in rows if r['case'] == case.id]
        sc = case.scenario
        alpha = measured_alpha(sc['sim_robot'], [r['seed'] for r in mine][:args.alpha_seeds],
                               sc['run']['duration'])
        b = bound_28(sc, alpha)
        d = describe([r['mean_sq_err_steady'] for r in mine if not r['diverged']])
        mc = f'{d["mean"]:.3g} [{d["ci95"][0]:.3g}, {d["ci95"][1]:.3g}], {d["n"]}'
        if 'bound_low' not in b:
            lines.append(f'| {case.id} | | | | n/a: {b["note"]} | {mc} | | |')
        elif not math.isfinite(b['bound_low']):
            lines.append(f'| {case.id} | {alpha:.3g} | {b["rho2_low"]:.3g} | 0 '
                         f'({b["binding"]}) | none: {b["note"]} | {mc} | - | - |')
        else:
            holds = d['ci95'][1] <= b['bound_low']
            lines.append(f'| {case.id} | {alpha:.3g} | {b["rho2_low"]:.3g} | {b["rho3"]:.3g} '
                         f'({b["binding"]}) | {b["bound_low"]:.3g} | {mc} | '
                         f'{"yes" if holds else "NO"} | {b["bound_low"] / d["mean"]:.3g}x |')
        record[case.id] = {'bound': b, 'monte_carlo': d}
    text = '\n'.join(lines) + '\n'
    print(text)
    (out / 'bound.md').write_text('# The bound (28) against Monte Carlo\n\n' + text + '\n'
                                  + 'beta and Theta are not given: 0 gives the smallest bound '
                                  'their true values could give.\n')
    (out / 'bound.json').write_text(json.dumps(record, indent=2, default=float))
    return 0


def cmd_params(args) -> int:
    """Print the parameter schema as Markdown (docs/parameters.md holds all of it)."""
    from .core import markdown
    sys.stdout.write(markdown(args.tables))
    return 0


def add_ros_parser(sub) -> None:
    """Register ``robot_vib_ctrl ros``."""
    from .ros.launcher import LAUNCH_ARGUMENTS
    r = sub.add_parser('ros', help='run a scenario over ROS 2: one process per node, recorded')
    r.add_argument('config', nargs='?', default=LAUNCH_ARGUMENTS['scenario'][0],
                   help=f"{LAUNCH_ARGUMENTS['scenario'][1]} [%(default)s]")
    r.add_argument('--set', action='append', default=[], metavar='SECTION.KEY=VALUE',
                   help='override a parameter (repeatable)')
    add_controller_option(r)
    r.add_argument('--duration', type=float, default=None,
                   help="simulated seconds [the scenario's run.duration]")
    r.add_argument('--domain-id', type=int, default=None,
                   help='ROS_DOMAIN_ID of the nodes [$ROS_DOMAIN_ID or 150]')
    r.add_argument('--logdir', default=None, help='logs and run directory [ros_logs/<time>]')
    r.add_argument('--mode', choices=('lockstep', 'realtime'),
                   default=LAUNCH_ARGUMENTS['mode'][0])
    r.add_argument('--no-record', action='store_true', help='do not start the recorder')
    r.add_argument('--quiet', action='store_true', help='no progress bar')
    r.add_argument('--ground-truth', action='store_true',
                   help='publish and record the ground-truth topics')
    r.add_argument('--timeout', type=float, default=None, help='wall-clock limit [s]')
    r.add_argument('--internal-reference', action='store_true',
                   help='the controller evaluates the reference itself (no reference node)')
    r.add_argument('--realtime-priority', type=int, default=None, metavar='P',
                   help="realtime mode: SCHED_FIFO priority of the loop's nodes, 0 = off "
                        '[40]; needs root or an rtprio limit')
    r.add_argument('--live', action='store_true',
                   help='serve the run to Foxglove / Lichtblick while it runs (WebSocket on '
                        '127.0.0.1; layout: docs/foxglove_layout.json)')
    r.add_argument('--live-port', type=int, default=None, metavar='P',
                   help='port of the live view, 0 = any free one [8765]')
    r.add_argument('--live-compat-port', type=int, default=None, metavar='P',
                   help='also serve viewers of the older subprotocol foxglove.websocket.v1 '
                        '(Foxglove Studio 1.48, Lichtblick <= 1.21) on this port, 0 = any free')
    r.set_defaults(func=cmd_ros)


def cmd_ros(args) -> int:
    """
    Run ``robot_vib_ctrl ros``: launch with a progress bar, wait, print the outcome.

    Then the metrics of the recorded run.
    """
    from .ros.launcher import (
        checked_scenario,
        exit_text,
        failure_report,
        launch,
        REALTIME_PRIORITY,
        scenario_duration,
    )
    domain = args.domain_id if args.domain_id is not None else int(
        os.environ.get('ROS_DOMAIN_ID', 150))
    logdir = Path(args.logdir or Path('ros_logs') / time.strftime('%Y%m%dT%H%M%S'))
    try:
        duration = args.duration
        if duration is None:
            duration = scenario_duration(args.config, controller_overrides(args))
        checked_scenario(args.config, controller_overrides(args), duration)   # before the bar
    except (ValueError, FileNotFoundError) as exc:
        print(f'robot_vib_ctrl ros: error: {exc}', file=sys.stderr)
        return 2
    priority = args.realtime_priority
    if priority is None:
        priority = REALTIME_PRIORITY if args.mode == 'realtime' else 0
    node_params = None
    ports = {'live_port': args.live_port, 'live_compat_port': args.live_compat_port}
    if args.live or any(p is not None for p in ports.values()):
        if args.no_record:
            print('robot_vib_ctrl ros: error: --live is served by the recorder: drop '
                  '--no-record', file=sys.stderr)
            return 2
        for name, port in ports.items():
            if port is not None and not 0 <= port <= 65535:
                print(f"robot_vib_ctrl ros: error: --{name.replace('_', '-')} {port}: a port "
                      'is in 0..65535 (0: any free one)', file=sys.stderr)
                return 2
        node_params = {'recorder': {'live': True, **{
            k: v for k, v in ports.items() if v is not None}}}
    bar, update = (progress_bar(f'{args.config} over ROS ({args.mode})') if not args.quiet
                   else (None, None))
    try:
        res = launch(args.config, controller_overrides(args), duration, domain, logdir,
                     mode=args.mode,
                     record=not args.no_record, ground_truth=args.ground_truth,
                     timeout=args.timeout, progress=update, priority=priority,
                     reference='internal' if args.internal_reference else 'topics',
                     node_params=node_params, on_live=_announce(bar) if node_params else None)
    except ValueError as exc:
        if bar is not None:
            bar.close()
        print(f'error: {exc}', file=sys.stderr)
        return 2
    if bar is not None:
        if res.ok:
            update(duration, duration)
        bar.close()
    for name, code in res.returncodes.items():
        how = ('  (SIGKILLed by the launcher)' if name in res.killed else
               '  (stopped by the launcher)' if name in res.stopped and code else '')
        print(f'{name:<12}exit {exit_text(code)}{how}')
    rtf = f'{res.real_time_factor:.2f}' if res.real_time_factor is not None else 'n/a'
    print(f'{"wall time":<12}{res.wall_time:.2f} s, real-time factor of the loop {rtf}')
    print(f'{"logs":<12}{res.logdir}')
    if res.ok and res.robot.get('faults'):
        print(f'{"robot":<12}{res.robot["robot_mode"]} (faults: {res.robot["faults"]})')
    if not res.ok:
        print(failure_report(res), file=sys.stderr)
    if res.run_dir is not None and (res.ok or res.returncodes.get('recorder') == 0):
        from .analysis.runs import load_run
        from .core import run_metrics
        from .metrics import format_metrics
        from .recording import RunFileError
        try:
            metrics = run_metrics(load_run(res.run_dir))
        except (RunFileError, KeyError, ValueError) as exc:
            print(f'the run file cannot be read ({exc})', file=sys.stderr)
        else:
            (res.logdir / 'metrics.json').write_text(json.dumps(metrics, indent=1))
            if not res.ok:
                print('metrics of the recorded part of the run:')
            print(format_metrics(metrics))
            print(f'{"run file":<12}{res.run_dir}  (robot_vib_ctrl report {res.run_dir})')
    return 0 if res.ok else 1


def _announce(bar):
    """Return ``on_live(text)``: print the live view's URL above the progress bar."""
    def on_live(text):
        if hasattr(bar, 'write'):                # a tqdm bar: the line goes above it
            bar.write(text, file=sys.stderr)
        else:
            print(text, file=sys.stderr, flush=True)
    return on_live


def add_controller_option(parser) -> None:
    """Add ``--controller SPEC``: ``controller.type`` (a built-in, entry point or module:Class)."""
    parser.add_argument('--controller', metavar='SPEC',
                        help='the controller: a built-in (adaptive_nn, resolved_rate, '
                             'wang_observer), an installed entry point, or your class as '
                             'module:Class (same as --set controller.type=SPEC)')


def controller_overrides(args) -> list[str]:
    """Return ``--set`` values with ``--controller`` first (a --set of its keys wins)."""
    spec = getattr(args, 'controller', None)
    return ([f'controller.type={spec}'] if spec else []) + list(getattr(args, 'set', []) or [])


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of all commands."""
    p = argparse.ArgumentParser(prog='robot_vib_ctrl', description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    r = sub.add_parser('run', help='run a scenario offline (no ROS), record it, print metrics')
    r.add_argument('config', nargs='?', default='paper',
                   help='shipped config (paper, ros, tuned, compare15) or a YAML path [paper]')
    r.add_argument('--set', action='append', default=[], metavar='SECTION.KEY=VALUE',
                   help='override a parameter, e.g. controller.varrho2=0.01 (repeatable)')
    r.add_argument('--seed', type=seed, help='override sim_robot.seed (an integer >= 0)')
    add_controller_option(r)
    r.add_argument('--out', help='run directory to write [runs/<config>-s<seed>-<time>]')
    r.add_argument('--overwrite', action='store_true', help='replace an existing run directory')
    r.add_argument('--no-record', action='store_true', help='do not write a run file')
    r.add_argument('--no-ground-truth', action='store_true',
                   help='leave the private ground-truth topics out of the run file')
    r.add_argument('--json', help='also write the metrics to this JSON file')
    r.add_argument('--quiet', action='store_true', help='no progress bar')
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser('reproduce', help='Sec. V.1 cases over seeds, as Markdown tables')
    rp.add_argument('configs', nargs='*', default=['paper', 'ros'],
                    help='scenarios to run the cases with [paper ros]')
    rp.add_argument('--seeds', type=int, nargs='+', default=[1, 2, 3])
    rp.add_argument('--set', action='append', default=[], metavar='SECTION.KEY=VALUE')
    rp.add_argument('--jobs', type=int, default=2, help='parallel processes [2]')
    rp.add_argument('--diagnostics', action='store_true',
                    help='also the variants that locate the error (varrho2 = 0.5)')
    rp.add_argument('--noise', action='store_true', help='also the E[xi^2] table')
    rp.add_argument('--markdown', help='also write the tables to this file')
    rp.add_argument('--figures', help="record the first seed's runs and draw the paper's "
                                      'comparison figures into this directory')
    rp.set_defaults(func=cmd_reproduce)
    rep = sub.add_parser('report', help='metrics and the paper figures from run files')
    rep.add_argument('runs', nargs='+', help='run directories or .mcap files (several: overlay)')
    rep.add_argument('--out', default='report', help='report directory [report]')
    rep.add_argument('--label', action='append', default=[],
                     help='legend label per run (default: the settings that differ)')
    rep.add_argument('--start', type=float, default=None, help='from this time [s]')
    rep.add_argument('--end', type=float, default=None, help='up to this time [s]')
    rep.set_defaults(func=cmd_report)
    rc = sub.add_parser('recover', help='salvage a run file whose writer was killed')
    rc.add_argument('run', help='broken run directory or .mcap file')
    rc.add_argument('--out', required=True, help='new run directory to write')
    rc.add_argument('--overwrite', action='store_true')
    rc.set_defaults(func=cmd_recover)
    u = sub.add_parser('urdf', help="print the URDF of a scenario's robot (what sim_robot "
                                    'publishes on /robot_description)')
    u.add_argument('config', nargs='?', default='paper',
                   help='shipped config or a YAML path [paper]')
    u.add_argument('--set', action='append', default=[], metavar='SECTION.KEY=VALUE',
                   help='override a parameter, e.g. sim_robot.robot.urdf=panda')
    u.set_defaults(func=cmd_urdf)
    st = sub.add_parser('study', help='seeds x parameter sets, batched, on local cores or Ray: '
                                      'rows (Parquet), summary with 95 %% intervals, figures')
    st.add_argument('spec', help='study spec (YAML: scenario, set, seeds, grid, cases)')
    st.add_argument('--out', help='study directory (resumed if it holds this study) '
                                  '[studies/<spec name>]')
    st.add_argument('--address', help="run on Ray: 'local' (an instance of this machine's own, "
                                      "on 127.0.0.1), 'auto' or ray://host:port (a cluster); "
                                      'default: local processes')
    st.add_argument('--workers', type=positive_int, help='local processes [every core]')
    st.add_argument('--chunk', type=positive_int, default=25,
                    help='seeds per batch (one task) [25]')
    st.add_argument('--no-figures', action='store_true')
    add_controller_option(st)
    st.add_argument('--quiet', action='store_true', help='no progress bar')
    st.set_defaults(func=cmd_study)
    tu = sub.add_parser('tune', help='tune controller gains with Optuna (TPE or CMA-ES): the '
                                     'best scenario, the Pareto front, held-out seeds')
    tu.add_argument('spec', help='tuning spec (YAML: scenario, set, train_seeds, test_seeds, '
                                 'sampler, sampler_seed, trials, params, objective, '
                                 'constraints)')
    tu.add_argument('--out', help='tuning directory (tune.sqlite resumes) [tuning/<spec name>]')
    tu.add_argument('--workers', type=positive_int,
                    help="workers sharing the trials' storage [1: deterministic]")
    tu.add_argument('--address', help="run the workers on Ray: 'local', 'auto' or "
                                      'ray://host:port')
    tu.add_argument('--quiet', action='store_true', help='no progress bar')
    add_controller_option(tu)
    tu.set_defaults(func=cmd_tune)
    bo = sub.add_parser('bound', help='the bound (28) for each case of a finished study, '
                                      'beside its Monte Carlo E|x~|^2')
    bo.add_argument('spec', help='the study spec')
    bo.add_argument('--out', help='its study directory [studies/<spec name>]')
    bo.add_argument('--alpha-seeds', type=positive_int, default=20,
                    help='vibration paths alpha (7) is measured on [20]')
    bo.set_defaults(func=cmd_bound)
    pa = sub.add_parser('params', help='every parameter: type, default, range, unit, equation')
    pa.add_argument('tables', nargs='*', metavar='TABLE',
                    help='sim_robot, controller, reference, run or node:<name> (sim_robot, '
                         'controller, reference, recorder) [all]')
    pa.set_defaults(func=cmd_params)
    add_ros_parser(sub)
    return p


def main(argv=None) -> int:
    """Entry point: bad input gives one clear line and exit status 2, never a traceback."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, FloatingPointError) as exc:
        print(f'robot_vib_ctrl {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except RuntimeError as exc:
        if type(exc).__name__ != 'PluginError':      # the user's controller failed
            raise
        print(f'robot_vib_ctrl {args.command}: error: {exc}', file=sys.stderr)
        return 1
    except OSError as exc:
        if type(exc).__name__ != 'RunWriteError':    # the run file could not be written
            raise
        print(f'robot_vib_ctrl {args.command}: error: {exc}', file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f'robot_vib_ctrl {args.command}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
