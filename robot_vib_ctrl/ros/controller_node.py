"""
Node ``controller``: the task-space velocity controller (the ``controller`` section).

Subscribes ``/joint_states`` (joints matched by NAME), ``/ee_position``, ``/x_des`` and
``/xd_des``; publishes ``/forward_velocity_controller/commands`` (Float64MultiArray, joint
velocities in the order of the ``joints`` parameter, no stamp, as UR's interface) and
``/controller/adaptive_state`` (the estimates used for that command, labelled segments).

* lockstep: the controller steps once per stamp t_k, when it holds ``/joint_states``,
  ``/ee_position``, ``/x_des`` and ``/xd_des`` all stamped t_k, and publishes exactly one
  command for it (docs/interfaces.md).
* realtime: it steps on every ``/joint_states`` (newer than the last one it stepped on) with
  the newest of the other three, and commands zero velocity once its joint states are older
  than ``state_timeout`` (wall time).

With ``reference: internal`` it evaluates the reference itself at the joint-state stamp
instead of subscribing ``/x_des`` and ``/xd_des`` (fewer messages in a realtime loop).

It never publishes a non-finite command (zero instead, with an error), survives malformed
joint states (error, counted) and commands zero velocity when it is stopped (SIGINT/SIGTERM).

Run: ``ros2 run robot_vib_ctrl controller --ros-args -p scenario:=ros``.
"""

from collections import Counter
import json
from pathlib import Path
import sys
import time

from geometry_msgs.msg import PointStamped, Vector3Stamped
import numpy as np
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from .. import topics as T
from ..core import (
    gives_arm,
    make_controller,
    make_reference,
    PluginError,
    run_settings,
    step_at,
)
from ..stamps import ns_to_seconds
from . import conversions as cv
from . import wire
from .parameters import SectionParameters
from .runtime import (
    COMMAND_PUB_QOS,
    LATCHED_QOS,
    LOCKSTEP_SUB_QOS,
    NodeError,
    PackageNode,
    POLL_PERIOD,
    REALTIME_SUB_QOS,
    run,
    WARN_PERIOD,
)

#: lockstep: incomplete ticks kept at most (only one is ever in flight)
MAX_PENDING = 100
_INPUTS = ('js', 'x', 'x_des', 'xd_des')
#: the topic of each input besides the joint states (what a waiting controller names)
_INPUT_TOPICS = {'x': T.EE_POSITION, 'x_des': T.X_DES, 'xd_des': T.XD_DES}
#: on exit, wait this long for the robot to acknowledge the zero command [s]
EXIT_ACK_TIMEOUT = 1.0


class ControllerNode(PackageNode):
    """Thin adapter around ``make_controller(scenario['controller'])``."""

    def __init__(self, **kwargs):
        super().__init__('controller', **kwargs)
        scenario = self.declare_scenario()
        self.mode = self.declare_mode()
        self.reference = self.declare_own('reference')
        self._params = SectionParameters(self, scenario.get('controller', {}), 'controller',
                                         on_change=self._on_gains)
        self._description = ''                   # the URDF from /robot_description, if used
        try:
            self._settings = run_settings(scenario.get('run', {}))
            self._ref = (make_reference(scenario.get('reference', {}))
                         if self.reference == 'internal' else None)
        except ValueError as exc:
            raise NodeError(f'invalid scenario: {exc}') from None
        self.period = self.declare_own('control_period', 1.0 / self._settings['control_rate'])
        self.state_timeout = self.declare_own('state_timeout')
        self.stats_file = self.declare_own('stats_file')
        self._ctrl = None
        self._pub_cmd = None
        self.steps = 0
        self._errors = [None, None]              # |x - x_des| at the first and last step
        self.counters: Counter = Counter()
        if self._own_robot():
            self._build()
        else:                                    # the ROS way: the arm from the robot
            self._sub_description = self.create_subscription(
                String, T.ROBOT_DESCRIPTION, self._on_description, LATCHED_QOS)
            self._wait_log = self.create_wall_timer(5.0, self._still_waiting)
            self.get_logger().info('controller.robot is not given: waiting for the arm on '
                                   f'{T.ROBOT_DESCRIPTION}')

    def _own_robot(self) -> bool:
        """Tell whether ``controller.robot`` gives the arm (else /robot_description does)."""
        return gives_arm(self._params.section.get('robot') or {})

    def _still_waiting(self) -> None:
        if self._ctrl is None:
            self.get_logger().warn(f'still waiting for {T.ROBOT_DESCRIPTION} (is sim_robot '
                                   'running? or give controller.robot.urdf)')

    def _on_description(self, msg: String) -> None:
        """Build the controller from the first /robot_description (a later one is ignored)."""
        if self._ctrl is not None:
            if msg.data != self._description:
                self.get_logger().warn(f'a new {T.ROBOT_DESCRIPTION} arrived: ignored (the '
                                       'controller keeps its arm; restart it to change it)',
                                       throttle_duration_sec=WARN_PERIOD)
            return
        self._description = msg.data
        try:
            self._build()
        except NodeError as exc:
            self.get_logger().error(str(exc))
            self.finish(1)
            return
        self.destroy_timer(self._wait_log)

    def _make(self, section: dict):
        """Return the controller of a ``controller`` section (the arm as this node has it)."""
        return make_controller(section, self._description, self.period)

    def _build(self) -> None:
        """Build the controller and start its topics."""
        try:
            self._ctrl = self._make(self._params.section)
        except ValueError as exc:
            raise NodeError(f'invalid scenario: {exc}') from None
        self.joints = tuple(self._ctrl.joints)
        self.declare_own('joints', list(self.joints))
        self._warm_up()
        self._labels = self._ctrl.labels()
        # inputs arrive as raw CDR (raw=True), read without rclpy message objects (wire.py)
        self._read_js = wire.JointStateReader(self.joints)
        self._read_point = wire.XyzStampedReader()
        self._read_vector = wire.vector3_reader()
        self._c = self._ctrl.initial_state()
        self._zero = np.zeros(len(self.joints))
        self._cmd_msg = Float64MultiArray()      # reused: publish serialises synchronously
        self._state_encoder = wire.Float64ArrayEncoder(self._labels)

        self._pub_cmd = self.create_publisher(Float64MultiArray, T.COMMANDS, COMMAND_PUB_QOS)
        self._pub_state = (self.create_publisher(Float64MultiArray, T.ADAPTIVE_STATE,
                                                 COMMAND_PUB_QOS) if self._labels else None)
        qos = LOCKSTEP_SUB_QOS if self.mode == 'lockstep' else REALTIME_SUB_QOS
        self.create_subscription(JointState, T.JOINT_STATES, self._on_js, qos, raw=True)
        self.create_subscription(PointStamped, T.EE_POSITION, self._on_ee, qos, raw=True)
        if self._ref is None:
            self.create_subscription(PointStamped, T.X_DES, self._on_x_des, qos, raw=True)
            self.create_subscription(Vector3Stamped, T.XD_DES, self._on_xd_des, qos,
                                     raw=True)
        self._n_inputs = len(_INPUTS) if self._ref is None else 2     # js, x
        self._pending: dict[int, dict] = {}      # lockstep: stamp ns -> inputs received
        self._latest: dict = {}                  # realtime: latest of each input
        self._last_ns = -1                       # stamp of the last command
        self._js_wall = None                     # realtime: receipt of the newest state
        self._stale = False
        self._retry = None
        if self.mode == 'realtime' and self.state_timeout > 0:
            self.create_wall_timer(min(self.state_timeout / 2, 0.05), self._check_stale)
        self.get_logger().info(f'{self.mode} mode, {self._ctrl.name}, joints '
                               f'{list(self.joints)}, period {self.period * 1e3:g} ms, '
                               f'reference from {self.reference}'
                               + (f', arm from {T.ROBOT_DESCRIPTION}' if self._description
                                  else ''))

    def _on_gains(self, section: dict) -> None:
        """
        Apply a runtime change of writable gains.

        The change makes a new controller from the changed section, with the same estimate
        vector (raises ValueError to refuse the change).
        """
        if self._ctrl is None:
            return
        ctrl = self._make(section)
        if ctrl.labels() != self._ctrl.labels() or tuple(ctrl.joints) != self.joints:
            raise ValueError('this change alters the structure of the controller: restart it')
        self._ctrl = ctrl

    def _warm_up(self) -> None:
        """
        Take one throw-away step so that the compiled kernels are loaded early.

        Its results are discarded (``step`` is functional); the compiled kernels are then
        loaded before the first real joint state arrives.
        """
        n = len(self.joints)
        x = np.array([0.2, 0.2, 0.4])
        with np.errstate(all='ignore'):
            try:
                self._ctrl.step(self.period, np.full(n, 0.3), np.zeros(n), x, x + 0.01,
                                np.zeros(3), self._ctrl.initial_state())
            except (ArithmeticError, ValueError, np.linalg.LinAlgError):
                pass

    # ----------------------------------------------------------------------------- inputs
    def _on_js(self, raw: bytes) -> None:
        try:
            ns, q, qd = self._read_js(raw)
        except ValueError as exc:
            self.counters['bad_joint_states'] += 1
            self.get_logger().error(f'{exc}: ignored ({self.counters["bad_joint_states"]} so '
                                    'far)', throttle_duration_sec=WARN_PERIOD)
            return
        self._input(ns, 'js', (q, qd))

    def _on_ee(self, raw: bytes) -> None:
        ns, x = self._read_point(raw)
        self._input(ns, 'x', x)

    def _on_x_des(self, raw: bytes) -> None:
        ns, x_des = self._read_point(raw)
        self._input(ns, 'x_des', x_des)

    def _on_xd_des(self, raw: bytes) -> None:
        ns, xd_des = self._read_vector(raw)
        self._input(ns, 'xd_des', xd_des)

    def _publish_command(self, u) -> None:
        """Publish joint velocities ``u`` on the command topic (one reused message)."""
        msg = self._cmd_msg
        msg.data = cv.to_array(u)
        self._pub_cmd.publish(msg)

    def _input(self, ns: int, key: str, value) -> None:
        if self.mode == 'realtime':
            if key == 'js':
                if ns <= self._last_ns:
                    self.counters['out_of_order_joint_states'] += 1
                    self.get_logger().warn(
                        f'/joint_states stamped {ns} ns, not newer than the last one used '
                        f'({self._last_ns} ns): ignored '
                        f'({self.counters["out_of_order_joint_states"]} so far)',
                        throttle_duration_sec=WARN_PERIOD)
                    return
                self._js_wall = time.monotonic()
                if self._stale:
                    self._stale = False
                    self.get_logger().info('joint states resumed: commanding again')
            self._latest[key] = value
            if key == 'js' and len(self._latest) == self._n_inputs:
                self._step(ns, self._latest)
            elif key == 'js':
                missing = [t for k, t in _INPUT_TOPICS.items()
                           if k not in self._latest and (self._ref is None or k == 'x')]
                self.get_logger().warn(f'joint states arrive, but nothing yet on {missing}: '
                                       'no command until every input has come once',
                                       throttle_duration_sec=WARN_PERIOD)
            return
        if ns <= self._last_ns:
            self.counters['late_inputs'] += 1
            self.get_logger().warn(f'{key} stamped {ns} ns at or before the last command '
                                   f'({self._last_ns} ns): ignored',
                                   throttle_duration_sec=WARN_PERIOD)
            return
        slot = self._pending.setdefault(ns, {})
        slot[key] = value
        if len(self._pending) > MAX_PENDING:
            oldest = min(self._pending)
            del self._pending[oldest]
            self.get_logger().warn(f'tick {oldest} ns never completed: dropped',
                                   throttle_duration_sec=WARN_PERIOD)
        self._try_lockstep()

    def _check_stale(self) -> None:
        if self._js_wall is None or self._stale:
            return
        age = time.monotonic() - self._js_wall
        if age > self.state_timeout:
            self._stale = True
            self.counters['stale_periods'] += 1
            self._pub_cmd.publish(cv.float64_array_msg(self._zero))
            self.get_logger().warn(f'newest /joint_states is {age:.3f} s old (> state_timeout '
                                   f'{self.state_timeout:g} s): commanded zero velocity, '
                                   'waiting for fresh joint states',
                                   throttle_duration_sec=WARN_PERIOD)

    # -------------------------------------------------------------------------- lockstep
    def _try_lockstep(self) -> None:
        complete = [ns for ns, slot in self._pending.items() if len(slot) == self._n_inputs]
        if not complete:
            return
        if self._pub_cmd.get_subscription_count() < 1:
            # the robot's command reader is not matched yet: a command now could be lost
            if self._retry is None:
                self._retry = self.create_wall_timer(POLL_PERIOD, self._try_lockstep)
            return
        if self._retry is not None:
            self.destroy_timer(self._retry)
            self._retry = None
        ns = min(complete)
        self._step(ns, self._pending.pop(ns))
        for old in [k for k in self._pending if k <= ns]:
            del self._pending[old]

    def _step(self, ns: int, inputs: dict) -> None:
        q, qd = inputs['js']
        c = self._c
        if self._ref is not None:
            x_des, xd_des = self._ref(ns_to_seconds(ns))
        else:
            x_des, xd_des = inputs['x_des'], inputs['xd_des']
        if not np.isfinite(np.concatenate((q, qd, inputs['x'], x_des, xd_des))).all():
            # a NaN/inf input is not stepped (the law could hide it in a finite command)
            self.counters['non_finite_inputs'] += 1
            self.get_logger().error(
                f'non-finite input at t={ns * 1e-9:.4f} s (joint state, /ee_position or '
                f'reference): commanded zero velocity ({self.counters["non_finite_inputs"]} '
                'so far)', throttle_duration_sec=WARN_PERIOD)
            self._pub_cmd.publish(cv.float64_array_msg(self._zero))
            self._last_ns = ns
            self.steps += 1
            return
        try:
            ev, c_next = step_at(self._ctrl, ns_to_seconds(ns), self.period, q, qd,
                                 inputs['x'], x_des, xd_des, c)
        except PluginError as exc:        # the user's controller failed: say so, stop
            self._pub_cmd.publish(cv.float64_array_msg(self._zero))
            self.get_logger().fatal(str(exc))
            self.finish(1)
            return
        u = ev.qd_c
        if not np.all(np.isfinite(u)):
            # never command a non-finite velocity; keep the last finite estimates
            self.counters['non_finite_commands'] += 1
            self.get_logger().error(
                f'controller produced a non-finite command at t={ns * 1e-9:.4f} s: commanded '
                f'zero velocity instead ({self.counters["non_finite_commands"]} so far)',
                throttle_duration_sec=WARN_PERIOD)
            u, c_next = self._zero, c
        self._publish_command(u)
        if self._pub_state is not None and (self.mode == 'lockstep'
                                            or self._pub_state.get_subscription_count() > 0):
            # realtime: not built nor sent when nobody listens (lockstep: always, the
            # recorder pairs it by count)
            self._pub_state.publish(self._state_encoder.encode(c))
        self._c = c_next
        self._last_ns = ns
        self.steps += 1
        err = float(np.linalg.norm(inputs['x'] - x_des))
        if self._errors[0] is None:
            self._errors[0] = err
        self._errors[1] = err

    # ------------------------------------------------------------------------------ exit
    def on_exit(self) -> None:
        """Command zero velocity (a stopped controller must not leave the robot moving)."""
        if self._pub_cmd is not None and self._pub_cmd.get_subscription_count() > 0:
            self._pub_cmd.publish(cv.float64_array_msg(self._zero))
            self._pub_cmd.wait_for_all_acked(Duration(seconds=EXIT_ACK_TIMEOUT))
            self.get_logger().info('stopped: commanded zero velocity')
        if self.stats_file:
            Path(self.stats_file).write_text(json.dumps(
                {'steps': self.steps, 'first_error': self._errors[0],
                 'last_error': self._errors[1],
                 **{k: int(v) for k, v in self.counters.items()}},
                indent=1))


def main(args=None) -> int:
    """Console script ``controller``."""
    return run(ControllerNode, args)


if __name__ == '__main__':
    sys.exit(main())
