"""
config/tuned.yaml on a few seeds: bounded, far below the "ros" configuration, commands in limit.

The 100-seed figures are study outputs (docs/study.md); here only what must hold with margin.
"""

import pytest

from robot_vib_ctrl.core.batch import simulate_batch
from robot_vib_ctrl.core.scenario import load_scenario
from robot_vib_ctrl.study.engine import flatten_metrics

SEEDS = [5, 6]
DURATION = 'run.duration=12'


@pytest.fixture(scope='module')
def rows():
    out = {}
    for name in ('tuned', 'ros'):
        sc = load_scenario(name, [DURATION])
        res = simulate_batch(sc, SEEDS)
        assert res.diverged == [None, None]
        out[name] = [flatten_metrics(m, 5) for m in res.metrics]
    return out


def test_the_tuned_configuration_tracks_far_below_the_ros_one(rows):
    for tuned, ros in zip(rows['tuned'], rows['ros'], strict=True):
        assert tuned['steady_max_err'] < 2.5e-4                  # measured ~6e-5 m at 12 s
        assert tuned['steady_max_err'] < 0.1 * ros['steady_max_err']


def test_its_commands_stay_within_1_1_rad_s_and_the_limit_acts_only_at_the_start(rows):
    for r in rows['tuned']:
        assert r['peak_cmd'] <= 1.1 * (1 + 1e-12)
        assert r['cmd_limited_s'] <= 1.5 and r['cmd_limited_until'] <= 2.0
        assert r['peak_cmd_steady'] < 0.8                         # ~0.3 rad/s measured
