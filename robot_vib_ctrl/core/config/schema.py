"""
The parameter schema of a scenario: every key of every section, once.

Each entry gives the type, the default, the range, the unit, a description citing the paper's
equation, and whether it may change while a node runs.  The core reads its parameters through
it (:meth:`Section.scalar`, :meth:`Section.vector`, :meth:`Section.get`), so defaults and ranges
live here only; :func:`check_scenario` refuses unknown keys (naming the nearest valid one),
values of the wrong type, out of range or not among the choices, offline and over ROS alike;
the ROS layer turns the same entries into parameter descriptors.  :data:`NODES` holds each
node's own parameters (mode, periods, watchdog...), declared from here too.

Keys are dotted (``rbf.nodes``, ``inner_loop.K_d``), as ROS names nested YAML keys.  Types:

* ``float``, ``int``, ``bool``, ``str``: one value;
* ``floats``: a number or a list of numbers (the reader broadcasts a number and checks the
  length it needs: 3 per axis, n per joint, n x n for a matrix);
* ``strs``: a list of names;
* ``str|floats``: ``theta_hat0``, the word ``nominal`` or numbers.
"""

from dataclasses import dataclass, field
import difflib
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from .params import vector

FloatArray = NDArray[np.float64]


class _Required:
    def __repr__(self) -> str:
        return 'required'


#: the default of a parameter that has none: it must be given
REQUIRED = _Required()


@dataclass(frozen=True)
class Param:
    """One parameter (see module docstring)."""

    type: str
    default: Any
    doc: str
    unit: str = ''
    low: float | None = None          # lower bound (inclusive, or exclusive with ``strict``)
    high: float | None = None         # upper bound (inclusive)
    strict: bool = False
    choices: tuple = ()
    writable: bool = False
    #: defaults that differ by the value of the sibling key ``type`` (e.g. per inner loop)
    by_type: dict = field(default_factory=dict)
    #: the controller types it applies to (empty: all)
    applies_to: tuple = ()
    #: equation tags of the paper (or of [15], ``(B7)``) it enters, and the argument name the
    #: function implementing the equation gives it (tested against the docstrings)
    eq: tuple = ()
    arg: str = ''
    #: the search range of ``robot_vib_ctrl tune`` (low, high), searched log-uniformly: a
    #: range of values worth trying, inside the valid range (empty: not tuned by default)
    tune: tuple = ()

    def range_text(self) -> str:
        """``> 0``, ``in [0, 1]``, ``one of 'a', 'b'`` or ''."""
        if self.choices:
            return 'one of ' + ', '.join(repr(c) for c in self.choices)
        lo = (f'> {self.low:g}' if self.strict else f'>= {self.low:g}') \
            if self.low is not None else ''
        if self.high is None:
            return lo
        if self.low is None:
            return f'<= {self.high:g}'
        return f'in {"(" if self.strict else "["}{self.low:g}, {self.high:g}]'

    def describe(self) -> str:
        """Return the one-line description a user reads (``ros2 param describe``)."""
        unit = f' [{self.unit}]' if self.unit else ''
        rng = self.range_text()
        dflt = '' if self.default is REQUIRED or self.default is None else \
            f'; default {self.default!r}'
        return f'{self.doc}{unit}' + (f' ({rng}{dflt})' if rng or dflt else '')


def _f(default, doc, unit='', low=None, high=None, strict=False, **kw) -> Param:
    return Param('float', default, doc, unit, low, high, strict, **kw)


def _v(default, doc, unit='', low=None, high=None, strict=False, **kw) -> Param:
    return Param('floats', default, doc, unit, low, high, strict, **kw)


POS = {'low': 0.0, 'strict': True}
#: the arms the package ships (robot.urdf)
ARMS = ('paper', 'panda', 'ur5e', 'ur10e')
NONNEG = {'low': 0.0}
#: the paper's controller, its baselines
NN, RR, WANG = 'adaptive_nn', 'resolved_rate', 'wang_observer'

SIM_ROBOT = {
    'seed': Param('int', 0, "seed of the robot's random streams (vibration, tracker, effort "
                  'sensor)', low=0),
    'physics_dt': _f(1e-3, 'integration step of (1) with the hidden loop', 's', **POS),
    'initial_q': _v(None, 'joint positions at t = 0 (default: zeros), held at rest by the '
                    'hidden loop', 'rad'),
    'gamma_model': Param('str', 'physical', 'Gamma(q) of (1): physical (-sum m_i J_vci^T) or '
                         "the paper's (31)-(32)", choices=('physical', 'paper')),
    'robot.urdf': Param('str', '', 'the arm as a URDF: a shipped arm (' + ', '.join(ARMS) +
                        '), a file path, or the document; exactly one of this and the DH '
                        'table (robot.joints, d, a, alpha, mass, com, inertia) is given'),
    'robot.base_link': Param('str', '', 'URDF: the chain starts here (default: the root link)'),
    'robot.tool_link': Param('str', '', "URDF: the end effector x is this link's origin "
                             '(default: the last link of the longest serial chain)'),
    'robot.off_chain': Param('str', 'fixed', 'URDF: joints off the chain (gripper fingers): '
                             'fixed (their mass lumped) or dropped (with their links)',
                             choices=('fixed', 'dropped')),
    'robot.joints': Param('strs', None, 'DH table: joint names, the command order'),
    'robot.d': _v(None, 'DH offsets d_i (Table 1)', 'm'),
    'robot.a': _v(None, 'DH lengths a_i = l_i (Table 1)', 'm'),
    'robot.alpha': _v(None, 'DH twists alpha_i', 'rad'),
    'robot.mass': _v(None, 'DH table: link masses (Table 1)', 'kg', **POS),
    'robot.com': _v(None, 'DH table: centre of mass of link i in DH frame i, 3 per link', 'm'),
    'robot.inertia': _v(None, 'DH table: inertia about the COM, axes of frame i: Ixx, Iyy, '
                        'Izz, Ixy, Ixz, Iyz per link', 'kg m^2'),
    'robot.gravity': _v([0.0, 0.0, -9.81], 'gravity in the base frame', 'm/s^2'),
    'inner_loop.type': Param('str', 'pi', "hidden torque loop: 'pi' (30) or 'pid_gravity'",
                             choices=('pi', 'pid_gravity')),
    'inner_loop.K_d': _v(10.0, 'velocity gain K_d of (30): scalar, n diagonal or n x n values',
                         'N m s/rad'),
    'inner_loop.K_i': _v(10.0, 'integral gain K_i of (30) (pid_gravity: of the position error '
                         'integral, in N m/(rad s))', 'N m/rad', by_type={'pid_gravity': 5.0}),
    'inner_loop.K_p': _v(20.0, 'pid_gravity: position gain', 'N m/rad'),
    'inner_loop.gravity_scale': _f(1.0, "pid_gravity: scale of the manufacturer's gravity "
                                   'model (1: exact)'),
    'inner_loop.tau_max': _v(None, 'pi: torque saturation per joint (absent: none)', 'N m',
                             **POS),
    'vibration.enabled': Param('bool', True, 'base vibration (33) on'),
    'vibration.b': _v([0.5, 0.5, 0.5], 'time constants b_i of (33)', 's', **POS),
    'vibration.power': _v([2.0, 2.0, 2.0], 'noise power A_i of (33) (Simulink band-limited '
                          'white noise)', '(m/s^2)^2 s', **NONNEG),
    'vibration.t_c': _f(0.05, 'noise sample time t_c of (33)', 's', **POS),
    'tracker.noise_std': _f(0.0, 'standard deviation of the tracker reading x, per axis', 'm',
                            **NONNEG),
    'limits.velocity': _v(3.14, 'command velocity limit: one for all joints or one per joint '
                          '(the firmware; a URDF arm: its <limit velocity>)', 'rad/s', **POS),
    'limits.acceleration': _v(2000.0, 'command acceleration limit: one for all joints or one '
                              'per joint', 'rad/s^2', **POS),
    'limits.jerk': _v(None, 'command jerk limit, one for all joints or one per joint (absent: '
                      'none; Franka publishes one)', 'rad/s^3', **POS),
    'limits.policy': Param('str', 'shape', 'shape: scale the command down (UR-like); strict: '
                           'reject it and stop (Franka-like)', choices=('shape', 'strict')),
    'limits.rate_limiter': Param('bool', False, "strict: first clip each joint's command to the "
                                 "velocity, acceleration and jerk limits (libfranka's "
                                 'limitRate, on the client side of a real Franka)'),
    'limits.fault_names': Param('str', 'generic', "the fault reasons' wording: generic, or "
                                "franka (joint_velocity_violation, joint_motion_generator_"
                                'acceleration_discontinuity, communication_constraints_'
                                'violation...)', choices=('generic', 'franka')),
    'stop.category': Param('int', 1, 'stop category (IEC 60204-1) of a protective stop: 1 '
                           'decelerates, then brakes; 0 brakes at once', low=0, high=1),
    'stop.deceleration': _v(None, "category 1: each joint's deceleration of the stop ramp "
                            "(absent: the node's decel_limit, on the fastest joint)", 'rad/s^2',
                            **POS),
    'stop.standstill': _f(None, 'category 1: the brakes engage only once every joint is below '
                          'this speed (absent: when the command ramp reaches zero)', 'rad/s',
                          **POS),
    'stop.max_time': _f(2.0, 'category 1: brakes engage at the latest this long after the ramp '
                        'reached zero', 's', **POS),
    'timing.timeout': _f(None, "command receive timeout, the robot's watchdog (absent: the "
                         "node's watchdog_timeout, 0.05 s)", 's', **POS),
    'timing.lost_limit': Param('int', 0, 'consecutive control cycles without a new command '
                               'after which the robot stops (0: no limit; Franka: 20)', low=0,
                               high=100000),
    'command_loss': _f(0.0, 'probability that a command is lost on its way, per command, to '
                       "test a controller's tolerance (its own seeded stream)", '', low=0.0,
                       high=0.99),
    'profile': Param('str', '', 'robot profile: paper, ur_e, franka, rsi_egm '
                     '(config/profiles/) or a profile YAML of your own; the firmware of a '
                     'closed controller users meet: its arm, rate, delay, limits, stops and '
                     'faults are defaults under this file (given as an override: over it)'),
    'effort_sensor.type': Param('str', 'model', "/joint_states effort: 'model' (the chain "
                                "below) or 'none' (empty)", choices=('model', 'none')),
    'effort_sensor.cutoff': _f(100.0, 'first-order low-pass of the torque estimate (0: off)',
                               'Hz', **NONNEG),
    'effort_sensor.bias_std': _f(0.1, 'per-joint offset, drawn once per robot', 'N m',
                                 **NONNEG),
    'effort_sensor.noise_std': _f(0.05, 'white noise per sample', 'N m', **NONNEG),
    'effort_sensor.resolution': _f(0.01, 'quantisation step (0: off)', 'N m', **NONNEG),
    'friction.viscous': _v(0.0, 'hidden joint friction, not in the paper: viscous F_v of '
                           '-(F_v qd + F_c tanh(qd/v_s)) (0: none)', 'N m s/rad', **NONNEG),
    'friction.coulomb': _v(0.0, 'hidden joint friction: Coulomb F_c (0: none)', 'N m',
                           **NONNEG),
    'friction.velocity_scale': _f(0.05, 'hidden joint friction: smoothing v_s of the Coulomb '
                                  'term', 'rad/s', **POS),
    'brakes.torque': _v(None, 'holding torque of each joint brake (default: twice a bound of '
                        'the static gravity load + 1 N m)', 'N m', **POS),
}

CONTROLLER = {
    'type': Param('str', NN, "'adaptive_nn' (the paper, (13)-(27)), 'resolved_rate' or "
                  "'wang_observer' (baselines), an installed controller's entry point, or "
                  "your class as 'module:Class' (docs/your_controller.md; its own parameters are "
                  'params.<key>, checked against its PARAMS)'),
    'robot.urdf': Param('str', '', "the arm's structure as a URDF (a shipped arm, a file or "
                        'the document); with neither this nor a DH table, the structure comes '
                        "from /robot_description (offline: the robot's URDF)"),
    'robot.base_link': Param('str', '', 'URDF: the chain starts here (default: the root link)'),
    'robot.tool_link': Param('str', '', 'URDF: the end-effector link (default: the last link '
                             'of the longest serial chain)'),
    'robot.off_chain': Param('str', 'fixed', 'URDF: joints off the chain: fixed or dropped',
                             choices=('fixed', 'dropped')),
    'robot.joints': Param('strs', None, 'DH table: joint names of the datasheet, the command '
                          'order'),
    'robot.d': _v(None, 'DH d_i (datasheet); theta_hat0 nominal takes a, d from here', 'm'),
    'robot.a': _v(None, 'DH a_i (datasheet)', 'm'),
    'robot.alpha': _v(None, 'DH alpha_i (datasheet)', 'rad'),
    'locked_joints': Param('strs', [], 'joints commanded zero (their row of (19) is zeroed)'),
    'pinv_damping': _f(0.0, 'damped least squares of the J_hat^+ of (13) (0: plain '
                       'pseudo-inverse)', '', writable=True, eq=('(13)',), arg='damping',
                       **NONNEG),
    'command_limit': _f(0.0, 'not in the paper: scale qd_c so that max |qd_ci| <= this (0: '
                        'off)', 'rad/s', writable=True, **NONNEG),
    # --- the paper's controller (13)-(27)
    'gamma_model': Param('str', 'paper', "structure of Q(q, z) of (8): 'paper' ((31)-(32)) or "
                         "'physical'", choices=('paper', 'physical'), applies_to=(NN,)),
    'varpi': _v(REQUIRED, 'varpi_j of the performance function (14)', 'm', writable=True,
                applies_to=(NN,), eq=('(14)',), arg='varpi', **POS),
    'varrho0': _v(1.0, 'varrho_0: task-space gain of (13)', '', writable=True,
                  applies_to=(NN,), eq=('(13)',), arg='varrho0', tune=(0.5, 100.0), **POS),
    'varrho1': _f(1.0, 'varrho_1 of (14)', '', writable=True, applies_to=(NN,), eq=('(14)',),
                  arg='varrho1', tune=(0.1, 20.0), **POS),
    'varrho2': _f(REQUIRED, 'varrho_2 of (20) and (26)', '', writable=True, applies_to=(NN,),
                  eq=('(20)', '(26)'), arg='varrho2', tune=(0.01, 10.0), **POS),
    'eps': _v(5.0, 'epsilon_i of U_bar (22)', '', writable=True, applies_to=(NN,),
              eq=('(22)',), arg='eps', tune=(0.1, 50.0), **POS),
    'lambda1': _f(3.0, 'lambda_1: adaptation gain of theta_hat (24)', '', writable=True,
                  applies_to=(NN,), eq=('(24)',), arg='lam1', tune=(0.01, 30.0), **NONNEG),
    'lambda2': _f(10.0, 'lambda_2: adaptation gain of beta_hat (25)', '', writable=True,
                  applies_to=(NN,), eq=('(25)',), arg='lam2', tune=(0.1, 100.0), **NONNEG),
    'lambda3': _f(3.0, 'lambda_3: adaptation gain of Theta_hat (26) (not in the paper)', '',
                  writable=True, applies_to=(NN,), eq=('(26)',), arg='lam3', tune=(0.01, 30.0),
                  **NONNEG),
    'lambda4': _v(3.0, 'lambda_4i: adaptation gains of Upsilon_hat (27)', '', writable=True,
                  applies_to=(NN,), eq=('(27)',), arg='lam4', tune=(0.01, 30.0), **NONNEG),
    'gamma1': _f(0.01, 'gamma_1: leakage of (24)', '', writable=True, applies_to=(NN,),
                 eq=('(24)',), arg='gam1', tune=(1e-4, 1.0), **NONNEG),
    'gamma2': _f(0.01, 'gamma_2: leakage of (25)', '', writable=True, applies_to=(NN,),
                 eq=('(25)',), arg='gam2', tune=(1e-4, 1.0), **NONNEG),
    'gamma3': _f(0.01, 'gamma_3: leakage of (26)', '', writable=True, applies_to=(NN,),
                 eq=('(26)',), arg='gam3', tune=(1e-4, 1.0), **NONNEG),
    'gamma4': _v(0.01, 'gamma_4i: leakage of (27)', '', writable=True, applies_to=(NN,),
                 eq=('(27)',), arg='gam4', tune=(1e-4, 1.0), **NONNEG),
    'theta_hat0': Param('str|floats', 'nominal', "theta_hat(0) of (24): 'nominal' (the "
                        'datasheet or URDF lengths: a1, a2, a3, d5 for Table 1), a scalar '
                        '(all) or one value per parameter', 'm', applies_to=(NN,)),
    'theta_perturbation': _f(0.0, "with theta_hat0 'nominal': theta_hat_k(0) = theta_k (1 + s_k "
                             'delta), s_k = +1, -1, +1, ... alternating (a stated error of the '
                             'nominal lengths)', '', applies_to=(NN,), low=0.0, high=0.9),
    'beta_hat0': _f(0.04, 'beta_hat(0) of (25)', '', applies_to=(NN,), **NONNEG),
    'Theta_hat0': _f(0.4, 'Theta_hat(0) of (26): every entry', '', applies_to=(NN,)),
    'Upsilon_hat0': _v(10.0, 'Upsilon_hat(0) of (27): diagonal (scalar or per joint)', '',
                       applies_to=(NN,), tune=(0.005, 5.0), **POS),
    'rbf.nodes': Param('int', 7, 'RBF centres per input of the network S of (3) in U_i (23)',
                       low=1, high=1000, applies_to=(NN,), eq=('(3)', '(23)')),
    'rbf.span': _f(1.0, 'RBF centres evenly in [-span, span]', '', applies_to=(NN,), **NONNEG),
    'rbf.width': _f(1.0, 'RBF Gaussian width eta of (3)', '', applies_to=(NN,), eq=('(3)',),
                    **POS),
    'projection.enabled': Param('bool', False, 'not in the paper: box projection of the '
                                'estimates after each step', writable=True, applies_to=(NN,)),
    'projection.theta_rel_min': _f(0.5, 'theta_hat >= this x nominal', '', writable=True,
                                   applies_to=(NN,)),
    'projection.theta_rel_max': _f(1.5, 'theta_hat <= this x nominal', '', writable=True,
                                   applies_to=(NN,)),
    'projection.beta_max': _f(1.0, 'beta_hat <= this', '', writable=True, applies_to=(NN,),
                              **POS),
    'projection.Theta_abs_max': _f(1.0, '|Theta_hat entries| <= this', '', writable=True,
                                   applies_to=(NN,), **POS),
    'projection.Upsilon_diag_min': _f(0.0, 'Upsilon_hat diagonal >= this', '', writable=True,
                                      applies_to=(NN,), **NONNEG),
    'projection.Upsilon_diag_max': _f(1.0, 'Upsilon_hat diagonal <= this', '', writable=True,
                                      applies_to=(NN,), **POS),
    'projection.Upsilon_offdiag_abs_max': _f(0.0, '|Upsilon_hat off-diagonal| <= this', '',
                                             writable=True, applies_to=(NN,), **NONNEG),
    'null_space.gain': _f(0.0, 'not in the paper: gain k of the posture term k (I - J_hat^+ '
                          'J_hat)(q_0 - q) added to qd_r of (13) (0: off)', '1/s',
                          writable=True, applies_to=(NN,), tune=(0.01, 20.0), **NONNEG),
    'null_space.centre': _v(None, 'not in the paper: the posture q_0 of the null-space term '
                            '(required with a gain)', 'rad', applies_to=(NN,)),
    # --- resolved rate
    'K': _v(5.0, 'resolved_rate: task-space gain', '1/s', writable=True, applies_to=(RR,),
            tune=(0.5, 100.0), **POS),
    # --- [15], reconstructed (docs/model.md)
    'gamma': _v(REQUIRED, 'wang_observer: task-space gain of (B1)', '', writable=True,
                applies_to=(WANG,), eq=('(B1)',), arg='gamma', **POS),
    'Gamma_d': _v(1.0, 'wang_observer: adaptation gain of a_hat_d (B7)', '', writable=True,
                  applies_to=(WANG,), eq=('(B7)',), arg='Gamma_d', **NONNEG),
    'Lambda': _v(REQUIRED, 'wang_observer: scaling of the dynamics term of (B6)', '',
                 writable=True, applies_to=(WANG,), eq=('(B6)',), arg='Lam', **POS),
    'Lambda_I': _v(0.2, 'wang_observer: adaptation gain of w_hat_I (B8)', '', writable=True,
                   applies_to=(WANG,), eq=('(B8)',), arg='Lambda_I', **NONNEG),
    'a_hat_d0': _v(0.0, 'wang_observer: a_hat_d(0) of (B7)', '', applies_to=(WANG,)),
    'w_hat_I0': _v(2.0, 'wang_observer: w_hat_I(0) of (B8), estimate of K_P^-1 K_I', '',
                   applies_to=(WANG,), **POS),
    'bias': Param('bool', True, 'wang_observer: constant-torque columns in Y_d (B4) (the PI '
                  'integrator offset)', applies_to=(WANG,)),
    'w_hat_I_min': _f(0.01, 'wang_observer: lower bound of w_hat_I', '', writable=True,
                      applies_to=(WANG,), **POS),
    'w_hat_I_max': _f(100.0, 'wang_observer: upper bound of w_hat_I', '', writable=True,
                      applies_to=(WANG,), **POS),
}

REFERENCE = {
    'type': Param('str', 'paper', "'paper' (the trajectory (29)) or 'point' (a fixed point)",
                  choices=('paper', 'point')),
    'centre': _v([0.2, 0.2, 0.4], '(29): centre', 'm'),
    'radii': _v([0.1, 0.1, 0.2], '(29): radii r_x, r_y, r_z', 'm'),
    'omega': _f(float(np.pi / 12.5), '(29): angular rate', 'rad/s', **POS),
    'point': _v(REQUIRED, "type 'point': the point", 'm'),
    'home': _v(None, 'home pose of a URDF arm: the robot starts there and the default circle '
               "passes through its end effector (default: a shipped arm's, else mid-range "
               'joints)', 'rad'),
    'workspace_min': _v([-0.7, -0.7, 0.0], '/clicked_point goals must lie in [workspace_min, '
                        'workspace_max]', 'm'),
    'workspace_max': _v([0.7, 0.7, 1.0], 'see workspace_min', 'm'),
    'transition_time': _f(2.0, 'a /clicked_point goal is reached (at rest) after this', 's',
                          low=1e-3, high=1e6),
}

RUN = {
    'mode': Param('str', 'sampled', "'sampled' (a control rate, zero-order hold, delay: as "
                  "over ROS) or 'continuous' (the paper's continuous-time loop, offline only)",
                  choices=('sampled', 'continuous')),
    'duration': _f(25.0, 'simulated time', 's', **POS),
    'control_rate': _f(1000.0, 'sampled: controller rate (a command per period, held)', 'Hz',
                       **POS),
    'record_rate': _f(1000.0, 'rate of the recorded samples', 'Hz', **POS),
    'delay_periods': Param('int', 0, 'sampled: transport delay of the commands in control '
                           'periods (KUKA RSI / ABB EGM: 3 to 5)', low=0, high=5),
}

TABLES = {'sim_robot': SIM_ROBOT, 'controller': CONTROLLER, 'reference': REFERENCE, 'run': RUN}
#: the prefix of a plugin's parameters in the controller section
PLUGIN_PARAMS = 'params.'

# ------------------------------------------------------------------ each node's own parameters
# Not part of a scenario: how a node runs.  A default of None is derived by the node (from the
# scenario, or a list of the topic layer), as the doc says.  ``writable`` ones may be set while
# the node runs.
_PERIOD = {'unit': 's', 'low': 1e-5, 'high': 1.0}
_READ_ONLY_SCENARIO = {
    'scenario': Param('str', 'ros', 'shipped scenario name (paper, ros, tuned, compare15) or '
                      'path of a scenario YAML file'),
    'overrides': Param('strs', [], 'section.key=value overrides applied to the scenario'),
}
_COMMON = {
    'mode': Param('str', 'lockstep', "'lockstep': the simulation advances one control period "
                  "per command (as fast as the machine allows, exact); 'realtime': on a "
                  'wall-clock timer', choices=('lockstep', 'realtime')),
    'realtime_priority': Param('int', 0, 'SCHED_FIFO priority of all threads of the node '
                               '(1..99; 0: normal scheduling)', low=0, high=99),
}
_STATS = Param('str', '', "write timing statistics and rejection counters as JSON here at exit "
               "('': no)")

SIM_ROBOT_NODE = {
    **_READ_ONLY_SCENARIO, **_COMMON,
    'control_period': _f(None, 'command period: one command is held (zero-order hold) for this '
                         "long; a multiple of the internal integration step (default: 1 / the "
                         "scenario's run.control_rate)", **_PERIOD),
    'delay_periods': Param('int', None, "lockstep: 0 applies the command of tick k during "
                           '[t_k, t_k+1); 1 applies the previous one (one period of transport '
                           "delay, zero before the first), d > 1 the one d periods old "
                           "(default: the scenario's run.delay_periods)", low=0, high=5),
    'duration': _f(None, "simulated seconds to run, then the node exits (default: the "
                   "scenario's run.duration; 0: run until stopped)", 's', low=0.0, high=1e9),
    'min_subscribers': Param('int', 0, 'tick 0 waits until /joint_states and /ee_position have '
                             'this many subscribers (0: no wait, as a real robot; the '
                             "package's launcher sets 1 or 2: controller and recorder)", low=0,
                             high=1000),
    'watchdog_timeout': _f(None, 'command watchdog, armed by the first valid command: '
                           'realtime, wall time since the last valid command; lockstep, wall '
                           'time waiting for the command of the current tick. On expiry the '
                           'robot decelerates, brakes and faults (0: off). While RUNNING not '
                           "below 2 control periods (at least 0.01 s) (default: the scenario's "
                           'sim_robot.timing.timeout, else 0.05 s)', 's', low=0.0,
                           high=60.0, writable=True),
    'decel_limit': _f(20.0, 'deceleration of a stop on the fastest joint (watchdog, strict '
                      'limits)', 'rad/s^2', low=1e-3, high=1e6),
    'stats_file': _STATS,
    'wait_for_clock_subscriber': Param('bool', False, 'tick 0 also waits for a /clock '
                                       "subscriber (the package's reference node; its launcher "
                                       'sets it when that node runs)'),
    'publish_ground_truth': Param('bool', False, 'also publish ground truth on '
                                  '/sim_robot/ground_truth/* (never seen by a controller)'),
    'joints': Param('strs', None, 'joint names, in the order of /joint_states and of the '
                    'commands (from the hidden robot model)'),
}

CONTROLLER_NODE = {
    **_READ_ONLY_SCENARIO, **_COMMON,
    'reference': Param('str', 'topics', "'topics': x_des, xd_des from /x_des, /xd_des (the "
                       "reference node); 'internal': evaluate the scenario's reference at the "
                       'joint-state stamp', choices=('topics', 'internal')),
    'control_period': _f(None, "sampling period of the adaptive laws (the robot's command "
                         "period; default: 1 / the scenario's run.control_rate)", **_PERIOD),
    'state_timeout': _f(0.1, 'realtime: command zero velocity once the newest /joint_states is '
                        'older than this (wall time; 0: off)', 's', low=0.0, high=60.0),
    'stats_file': _STATS,
    'joints': Param('strs', None, 'joint names: the order of the published commands; '
                    '/joint_states is matched to them by name (from controller.robot.joints)'),
}

REFERENCE_NODE = {
    **_READ_ONLY_SCENARIO, **_COMMON,
    'control_period': _f(None, 'lockstep: the reference of t + control_period is published on '
                         "/clock = t (default: 1 / the scenario's run.control_rate)",
                         **_PERIOD),
    'lookahead': Param('int', 20, 'lockstep: on /clock = t publish the reference of every tick '
                       'up to t + lookahead control periods (a clicked goal then starts that '
                       'much later)', low=1, high=90),
    'read_period': _f(0.005, 'lockstep: take the /clock messages every this many wall seconds, '
                      'at once (0: at every message); keep it below lookahead x '
                      'control_period', 's', low=0.0, high=1.0),
}

RECORDER_NODE = {
    'realtime_priority': _COMMON['realtime_priority'],
    'output': Param('str', REQUIRED, 'run directory to write (rosbag2 layout, one MCAP file)'),
    'topics': Param('strs', None, 'topics to record, with /joint_states (types from '
                    'robot_vib_ctrl.topics; default: every topic of a run)'),
    'lockstep': Param('bool', True, 'log the i-th unstamped message at the i-th /joint_states '
                      'stamp (lockstep protocol); else at the latest one'),
    'stop_after': _f(0.0, 'exit once every topic reached this simulation time (0: record '
                     'until stopped)', 's', low=0.0, high=1e9),
    'grace': _f(5.0, 'wall seconds to wait for the other topics once /joint_states reached '
                'stop_after', 's', low=0.0, high=3600.0),
    'read_period': _f(0.02, 'lockstep: take what arrived every this many wall seconds, one '
                      'wake-up for many messages (they wait in the DDS reader history; 0: '
                      'wake up at every message). Realtime logs unstamped messages at the '
                      'newest joint state: it reads at once (a wake-up costs more CPU than a '
                      'message: bench/bench_dds.py)', 's', low=0.0, high=1.0),
    'wait_for': Param('strs', [], 'latched topics whose first message must be in before '
                      '/joint_states is recorded (so it is logged at t = 0, e.g. '
                      '/sim_robot/robot_mode)'),
    'volatile_topics': Param('strs', [], 'topics read with a volatile reader, which writers of '
                             "any durability match (a user's controller with the default QoS); "
                             'the others are read transient local, which also gets what was '
                             'written before the reader matched'),
    'discovery_timeout': _f(20.0, 'wall seconds to wait for a publisher on every topic before '
                            'listening to /joint_states anyway', 's', low=0.0, high=3600.0),
    'scenario': Param('str', '', 'scenario the run was started with, stored in the run file '
                      '(empty: none)'),
    'overrides': Param('strs', [], 'its section.key=value overrides'),
    'transforms': Param('bool', True, 'also record /robot_description (meshes replaced by '
                        'primitives), /tf_static and /tf (the links, from the URDF of '
                        '/robot_description, and the frame x_des), for 3D viewers'),
    'tf_rate': _f(100.0, 'rate of /tf, in simulation time (0: at every joint state)', 'Hz',
                  low=0.0, high=1e6),
    'live': Param('bool', False, 'serve the run live to Foxglove / Lichtblick (foxglove-sdk '
                  'WebSocket server, subprotocol foxglove.sdk.v1)'),
    'live_host': Param('str', '127.0.0.1', 'address the live server binds (127.0.0.1: this '
                       'machine only)'),
    'live_port': Param('int', 8765, 'TCP port of the live server (0: any free port; the log '
                       'says which)', low=0, high=65535),
    'live_compat_port': Param('int', -1, 'also serve viewers that offer only the older '
                              'subprotocol foxglove.websocket.v1 (Foxglove Studio 1.48, '
                              'Lichtblick <= 1.21) on this port, relayed to the live server '
                              '(-1: not; 0: any free port)', low=-1, high=65535),
    'live_rate': _f(100.0, 'live: at most this many messages per simulated second on each '
                    'loop topic (0: every message)', 'Hz', low=0.0, high=1e6),
}

#: node name -> its own parameters
NODES = {'sim_robot': SIM_ROBOT_NODE, 'controller': CONTROLLER_NODE,
         'reference': REFERENCE_NODE, 'recorder': RECORDER_NODE}


def flatten(mapping: Mapping[str, Any], prefix: str = '') -> dict[str, Any]:
    """Nested mapping -> ``{'a.b': value}`` (the names ROS gives nested YAML keys)."""
    out: dict[str, Any] = {}
    for k, v in mapping.items():
        if isinstance(v, Mapping):
            out.update(flatten(v, f'{prefix}{k}.'))
        else:
            out[f'{prefix}{k}'] = v
    return out


def set_dotted(d: dict, dotted: str, value: Any) -> None:
    """Set ``d[a][b] = value`` for ``dotted = 'a.b'``."""
    keys = dotted.split('.')
    for k in keys[:-1]:
        d = d.setdefault(k, {})
        if not isinstance(d, dict):
            raise ValueError(f'override {dotted!r}: {k!r} is not a section')
    d[keys[-1]] = value


def unflatten(flat: Mapping[str, Any]) -> dict[str, Any]:
    """Inverse of :func:`flatten`."""
    out: dict[str, Any] = {}
    for key, v in flat.items():
        set_dotted(out, key, v)
    return out


def unknown_key_error(section: str, key: str, known) -> ValueError:
    """``unknown parameter controller.varho2 (did you mean controller.varrho2?)``."""
    same = [k for k in known if k.lower() == key.lower()]      # a case slip first
    near = same or difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    hint = f' (did you mean {section}.{near[0]}?)' if near else ''
    return ValueError(f'unknown parameter {section}.{key}{hint}')


def _is_number(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)


def _type_error(name: str, spec: Param, value) -> str | None:
    t = spec.type
    if t == 'float':
        ok = _is_number(value)
    elif t == 'int':
        ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
    elif t == 'bool':
        ok = isinstance(value, bool)
    elif t == 'str':
        ok = isinstance(value, str)
    elif t == 'strs':
        ok = isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)
    elif t in ('floats', 'str|floats'):
        ok = _is_number(value) or (isinstance(value, (list, tuple)) and
                                   all(_is_number(v) for v in value)) or \
            (t == 'str|floats' and isinstance(value, str))
    else:
        raise AssertionError(f'schema type {t!r} of {name}')
    if ok:
        return None
    what = {'float': 'a number', 'int': 'an integer', 'bool': 'true or false',
            'str': 'a string', 'strs': 'a list of names', 'floats': 'a number or a list of '
            'numbers', 'str|floats': 'a string or numbers'}[t]
    return f'parameter {name} must be {what}, got {value!r}'


def check_value(name: str, spec: Param, value) -> None:
    """ValueError (one line naming the parameter) unless ``value`` fits ``spec``."""
    if value is None:
        return
    why = _type_error(name, spec, value)
    if why is not None:
        raise ValueError(why)
    if spec.choices and value not in spec.choices:
        raise ValueError(f'parameter {name} must be {spec.range_text()}, got {value!r}')
    if spec.type in ('float', 'int', 'floats', 'str|floats') and not isinstance(value, str):
        check_range(name, spec, value)


def check_range(name: str, spec: Param, value) -> None:
    """ValueError unless every number of ``value`` is finite and within the range."""
    a = np.asarray(value, dtype=float).ravel()
    if not np.all(np.isfinite(a)):
        raise ValueError(f'parameter {name} must be finite, got {value!r}')
    bad = np.zeros(a.shape, bool)
    if spec.low is not None:
        bad |= (a <= spec.low) if spec.strict else (a < spec.low)
    if spec.high is not None:
        bad |= a > spec.high
    if np.any(bad):
        raise ValueError(f'parameter {name} must be {spec.range_text()}, got {value!r}')


def check_section(section: str, mapping: Mapping[str, Any]) -> None:
    """
    Refuse unknown keys and ill-typed or out-of-range values of one section.

    ``controller.params.*`` belong to a plugin, which checks them against its own schema.
    """
    table = TABLES[section]
    for key, value in flatten(mapping).items():
        if section == 'controller' and key.startswith(PLUGIN_PARAMS):
            continue
        spec = table.get(key)
        if spec is None:
            raise unknown_key_error(section, key, table)
        check_value(f'{section}.{key}', spec, value)


def check_scenario(scenario: Mapping[str, Mapping[str, Any]]) -> None:
    """:func:`check_section` on every section of a loaded scenario."""
    for section in TABLES:
        check_section(section, scenario.get(section) or {})


class Section:
    """
    Read parameters of one section (or sub-section) with the schema's defaults and ranges.

    ``Section('controller').scalar(p, 'varrho2')``; ``Section('sim_robot', 'vibration.')``
    reads the sub-mapping of ``vibration`` (keys ``b``, ``power``...).
    """

    def __init__(self, section: str, prefix: str = ''):
        self.section, self.prefix, self.table = section, prefix, TABLES[section]

    def check(self, p: Mapping[str, Any]) -> None:
        """Refuse keys of ``p`` this (sub-)section does not have."""
        for key in flatten(p):
            if self.prefix + key not in self.table:
                raise unknown_key_error(self.section, self.prefix + key, self.table)

    def sub(self, key: str) -> 'Section':
        """Return the sub-section ``key`` (e.g. ``projection``)."""
        return Section(self.section, f'{self.prefix}{key}.')

    def spec(self, key: str) -> Param:
        """Return the schema entry of ``key`` (relative to this sub-section)."""
        return self.table[self.prefix + key]

    def name(self, key: str) -> str:
        """Full dotted name, for messages: ``controller.projection.beta_max``."""
        return f'{self.section}.{self.prefix}{key}'

    def default(self, p: Mapping[str, Any], key: str):
        """Return the default of ``key`` (by the sibling ``type`` where it depends on it)."""
        spec = self.spec(key)
        return spec.by_type.get(p.get('type'), spec.default)

    def get(self, p: Mapping[str, Any], key: str, default=None):
        """
        Return the given value, checked, else the schema's default.

        ``default`` stands in where the schema derives the default (None there); a missing
        required parameter is a ValueError.
        """
        spec = self.spec(key)
        value = p.get(key)
        if value is None:
            value = self.default(p, key)
            if value is None:
                value = default
            if value is REQUIRED:
                raise ValueError(f'missing parameter {self.name(key)}')
            return value
        check_value(self.name(key), spec, value)
        return value

    def vector(self, p: Mapping[str, Any], key: str, size: int, *, broadcast: bool = True,
               default=None) -> FloatArray:
        """``key`` as ``size`` floats (a scalar broadcast), range-checked."""
        value = self.get(p, key, default)
        spec = self.spec(key)
        out = vector({key: value}, key, size, f'{self.section}.{self.prefix}',
                     broadcast=broadcast)
        check_range(self.name(key), spec, out)
        return out

    def scalar(self, p: Mapping[str, Any], key: str, default=None) -> float:
        """``key`` as one float, range-checked."""
        return float(self.vector(p, key, 1, broadcast=False, default=default)[0])


def _cell(text: str) -> str:
    return text.replace('|', '\\|')


def markdown(names=None) -> str:
    """
    Return the schema as Markdown tables, one per section and per node.

    ``names``: ``sim_robot``, ``controller``, ``reference``, ``run`` (the scenario sections)
    or ``node:<name>`` (a node's own parameters); default all.  ``docs/parameters.md`` is this
    text (``robot_vib_ctrl params``).
    """
    every = [*TABLES, *(f'node:{n}' for n in NODES)]
    names = every if not names else list(names)
    for name in names:
        if name not in every:
            near = difflib.get_close_matches(name, every, n=1, cutoff=0.5)
            raise ValueError(f'no parameter table {name!r}' +
                             (f' (did you mean {near[0]}?)' if near else '') +
                             f'; tables: {", ".join(every)}')
    out = []
    for name in names:
        node = name.startswith('node:')
        table = NODES[name[5:]] if node else TABLES[name]
        title = (f'Node `{name[5:]}`: its own parameters' if node else
                 f'Scenario section `{name}`')
        out += [f'## {title}', '', '| key | type | default | range | unit | writable | eq. | '
                'tune | meaning |', '|---|---|---|---|---|---|---|---|---|']
        for key, spec in table.items():
            dflt = spec.default
            dflt = 'required' if dflt is REQUIRED else 'derived' if dflt is None else \
                f'`{dflt!r}`'
            if spec.by_type:
                dflt += ''.join(f'; {t}: `{v!r}`' for t, v in spec.by_type.items())
            doc = spec.doc + (f' ({", ".join(spec.applies_to)} only)' if spec.applies_to and
                              len(spec.applies_to) < 3 else '')
            rng = spec.range_text() if not spec.choices else \
                ', '.join(f'`{c}`' for c in spec.choices)
            tune = f'[{spec.tune[0]:g}, {spec.tune[1]:g}]' if spec.tune else ''
            out.append(f'| `{key}` | {spec.type} | {_cell(dflt)} | {_cell(rng)} | '
                       f'{spec.unit} | {"yes" if spec.writable else ""} | '
                       f'{" ".join(spec.eq)} | {tune} | {_cell(doc)} |')
        out.append('')
    return '\n'.join(out)
