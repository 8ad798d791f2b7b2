"""Every ``--help`` works: the first command a newcomer types (argparse formats each help)."""

import argparse

import pytest

from robot_vib_ctrl.cli import build_parser, main


def _subcommands() -> list[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sorted(sub.choices)


@pytest.mark.parametrize('argv', [['--help']] + [[c, '--help'] for c in _subcommands()],
                         ids=lambda a: ' '.join(a))
def test_help_prints_and_exits_0(argv, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith('usage: robot_vib_ctrl'), out[:200]
    assert len(out) > 100


def test_every_subcommand_is_covered():
    assert {'run', 'ros', 'study', 'tune', 'report', 'urdf', 'params'} <= set(_subcommands())


@pytest.mark.parametrize('argv, says', [
    (['--live-compat-port', '70000'], '--live-compat-port 70000: a port is in 0..65535'),
    (['--live-port', '-2'], '--live-port -2: a port is in 0..65535'),
    (['--live-compat-port', '0', '--no-record'], '--live is served by the recorder'),
])
def test_ros_live_options_are_checked_before_anything_starts(argv, says, capsys):
    assert main(['ros', 'ros', '--duration', '1', *argv]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count('\n') == 1, err
