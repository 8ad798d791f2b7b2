"""
Command line of robot_vib_ctrl (``robot_vib_ctrl <command>`` or ``python -m robot_vib_ctrl``).

Commands: ``run`` (a scenario offline, recorded to a run file, metrics printed), ``reproduce``
(the Sec. V.1 tables) and ``urdf``.
"""

import argparse
import json
import sys
import time

from tqdm import tqdm


def progress_bar(desc: str):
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
    return bar, update


def seed(text: str) -> int:
    """argparse type of ``--seed``: an integer >= 0 (numpy's SeedSequence takes no other)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {text!r}') from None
    if value < 0:
        raise argparse.ArgumentTypeError(f'must be an integer >= 0, got {value}')
    return value


def cmd_run(args) -> int:
    """Run a scenario offline and print its metrics."""
    from .analysis.metrics import format_metrics
    from .core.scenario import load_scenario
    from .offline import run_scenario
    load_scenario(args.config, args.set)             # a bad parameter: before the progress bar
    bar, update = progress_bar(f'{args.config}') if not args.quiet else (None, None)
    t0 = time.perf_counter()
    try:
        result, metrics, out = run_scenario(args.config, args.set, seed=args.seed, out=args.out,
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
    from .core.params import section
    from .core.robot import RobotDescription, to_urdf
    from .core.scenario import load_scenario
    sc = load_scenario(args.config)
    sys.stdout.write(to_urdf(RobotDescription.from_mapping(section(sc['sim_robot'], 'robot'))))
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Argument parser of all commands."""
    p = argparse.ArgumentParser(prog='robot_vib_ctrl', description=__doc__.split('\n\n')[0])
    sub = p.add_subparsers(dest='command', required=True)
    r = sub.add_parser('run', help='run a scenario offline (no ROS), record it, print metrics')
    r.add_argument('config', nargs='?', default='paper',
                   help='shipped config name (paper, ros) or a YAML path [paper]')
    r.add_argument('--set', action='append', default=[], metavar='SECTION.KEY=VALUE',
                   help='override a parameter, e.g. controller.varrho2=0.01 (repeatable)')
    r.add_argument('--seed', type=seed, help='override sim_robot.seed (an integer >= 0)')
    r.add_argument('--out', help='run directory to write [runs/<config>-s<seed>-<time>]')
    r.add_argument('--overwrite', action='store_true', help='replace an existing run directory')
    r.add_argument('--no-record', action='store_true', help='do not write a run file')
    r.add_argument('--no-ground-truth', action='store_true',
                   help='leave the private ground-truth topics out of the run file')
    r.add_argument('--json', help='also write the metrics to this JSON file')
    r.add_argument('--quiet', action='store_true', help='no progress bar')
    r.set_defaults(func=cmd_run)
    rp = sub.add_parser('reproduce', help="Sec. V.1 cases over seeds, as Markdown tables")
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
    u = sub.add_parser('urdf', help="print the URDF of a scenario's robot")
    u.add_argument('config', nargs='?', default='paper')
    u.set_defaults(func=cmd_urdf)
    from .ros.launcher import add_subparser as add_ros_subparser   # ROS layer hook
    add_ros_subparser(sub)
    return p


def main(argv=None) -> int:
    """Entry point: bad input gives one clear line and exit status 2, never a traceback."""
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError, FloatingPointError) as exc:
        print(f'robot_vib_ctrl {args.command}: error: {exc}', file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f'robot_vib_ctrl {args.command}: interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
