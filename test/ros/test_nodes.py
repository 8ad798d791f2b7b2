"""Nodes and conversions in-process (own rclpy context and domain; no peer processes)."""

import numpy as np
import pytest
from rclpy.parameter import Parameter

from robot_vib_ctrl.ros import conversions as cv
from robot_vib_ctrl.stamps import seconds_to_ns


def test_sim_robot_parameters_are_public_and_the_black_box_stays_hidden(context):
    from robot_vib_ctrl.ros.sim_robot_node import SimRobotNode
    node = SimRobotNode(context=context, parameter_overrides=[
        Parameter('overrides', value=['sim_robot.seed=7', 'run.delay_periods=0'])])
    try:
        names = set(node._parameters) - {'use_sim_time', 'start_type_description_service'}
        assert names == {'scenario', 'mode', 'joints', 'control_period', 'delay_periods',
                         'duration', 'min_subscribers', 'watchdog_timeout', 'decel_limit',
                         'stats_file', 'wait_for_clock_subscriber', 'publish_ground_truth'}
        assert not node.has_parameter('overrides')      # it held a hidden value: undeclared
        assert node._robot.sim.seed == 7                     # ... but it was applied
        assert node.get_parameter('delay_periods').value == 0
        assert node.get_parameter('control_period').value == pytest.approx(1e-3)
        assert node.get_parameter('joints').value == [f'joint{i}' for i in range(1, 6)]
        for name in names:
            d = node.describe_parameter(name)
            assert d.description, name
            assert d.read_only == (name != 'watchdog_timeout'), name
        assert node.describe_parameter('delay_periods').integer_range[0].to_value == 5
        assert not node.get_parameter('publish_ground_truth').value
        pubs = {t for t, _ in node.get_publisher_names_and_types_by_node('sim_robot', '/')}
        assert pubs >= {'/clock', '/joint_states', '/ee_position'}
        assert not any('ground_truth' in t for t in pubs)
    finally:
        node.destroy_node()


def test_sim_robot_refuses_to_switch_its_watchdog_off_while_running_and_logs_changes(context):
    from robot_vib_ctrl.ros.sim_robot_node import SimRobotNode
    node = SimRobotNode(context=context)
    try:
        for value in (0.0, 0.001):                     # off, or below 2 periods (10 ms)
            result, = node.set_parameters([Parameter('watchdog_timeout', value=value)])
            assert not result.successful
            assert 'refused while the robot is RUNNING' in result.reason, result.reason
            assert node.get_parameter('watchdog_timeout').value == 0.05
        result, = node.set_parameters([Parameter('watchdog_timeout', value=0.5)])
        assert result.successful
        assert node.get_parameter('watchdog_timeout').value == 0.5
        result, = node.set_parameters([Parameter('watchdog_timeout', value=0.02)])
        assert result.successful                       # 20 ms: above the minimum
    finally:
        node.destroy_node()


def test_controller_and_reference_declare_their_parameters(context):
    from robot_vib_ctrl.ros.controller_node import ControllerNode
    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    c = ControllerNode(context=context)
    r = ReferenceNode(context=context)
    try:
        assert c.get_parameter('joints').value == [f'joint{i}' for i in range(1, 6)]
        assert c.get_parameter('control_period').value == pytest.approx(1e-3)
        assert c.get_parameter('mode').value == r.get_parameter('mode').value == 'lockstep'
        assert c.describe_parameter('scenario').read_only
    finally:
        c.destroy_node()
        r.destroy_node()


def test_every_parameter_of_a_node_is_declared_from_the_schema(context, tmp_path):
    """Own parameters from NODES, scenario keys from their section: the schema's description."""
    from robot_vib_ctrl.core import NODES, TABLES
    from robot_vib_ctrl.ros.controller_node import ControllerNode
    from robot_vib_ctrl.ros.recorder_node import RecorderNode
    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    from robot_vib_ctrl.ros.sim_robot_node import SimRobotNode
    nodes = [SimRobotNode(context=context), ControllerNode(context=context),
             ReferenceNode(context=context),
             RecorderNode(context=context, parameter_overrides=[
                 Parameter('output', value=str(tmp_path / 'run'))])]
    try:
        for node in nodes:
            node.apply_priority()
            table, section = NODES[node.get_name()], TABLES.get(node.get_name(), {})
            names = set(node._parameters) - {'use_sim_time', 'start_type_description_service'}
            assert 'realtime_priority' in names
            for name in names:
                spec = table.get(name) or section[name]
                d = node.describe_parameter(name)
                assert d.description == spec.describe(), (node.get_name(), name)
                assert d.read_only == (not spec.writable), (node.get_name(), name)
            own = {k for k in table if k != 'overrides' or node.get_name() != 'sim_robot'}
            assert own <= names, own - names
    finally:
        for node in nodes:
            node.destroy_node()


def test_bad_mode_is_a_clear_error(context):
    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    from robot_vib_ctrl.ros.runtime import NodeError
    with pytest.raises(NodeError, match="^parameter mode must be one of 'lockstep', "
                                        "'realtime', got 'fast'$"):
        ReferenceNode(context=context, parameter_overrides=[Parameter('mode', value='fast')])


def test_joint_order_matches_by_name_and_rejects_unknown_or_missing():
    order = cv.JointOrder(['a', 'b', 'c'])
    msg = cv.joint_state_msg(5, ['c', 'a', 'b'], np.array([3.0, 1.0, 2.0]),
                             np.array([30.0, 10.0, 20.0]), np.zeros(3))
    q, qd = order(msg)
    np.testing.assert_array_equal(q, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(qd, [10.0, 20.0, 30.0])
    with pytest.raises(ValueError, match=r"missing joints \['c'\]"):
        order(cv.joint_state_msg(5, ['a', 'b'], np.zeros(2), np.zeros(2), np.zeros(2)))
    with pytest.raises(ValueError, match=r"unknown joints \['gripper'\]"):
        order(cv.joint_state_msg(5, ['a', 'b', 'c', 'gripper'], np.zeros(4), np.zeros(4),
                                 np.zeros(4)))
    bad = cv.joint_state_msg(5, ['a', 'b', 'c'], np.zeros(2), np.zeros(3), np.zeros(3))
    with pytest.raises(ValueError, match='3 names but 2 positions'):
        order(bad)


def test_conversions_round_trip():
    ns = 12 * 10**9 + 345
    assert cv.stamp_ns(cv.time_msg(ns)) == ns
    assert seconds_to_ns(0.0015) == 1_500_000
    assert cv.stamp_ns(cv.clock_msg(ns).clock) == ns
    p = cv.point_msg(ns, np.array([1.0, 2.0, 3.0]), 'base_link')
    assert p.header.frame_id == 'base_link' and cv.stamp_ns(p.header.stamp) == ns
    np.testing.assert_array_equal(cv.point_xyz(p), [1.0, 2.0, 3.0])
    v = cv.vector3_msg(ns, np.array([-1.0, 0.5, 2.0]), 'base_link')
    np.testing.assert_array_equal(cv.vector3_xyz(v), [-1.0, 0.5, 2.0])
    data = np.arange(5.0)
    m = cv.float64_array_msg(data, [('theta_hat', 2), ('beta_hat', 3)])
    assert cv.float64_array_labels(m) == [('theta_hat', 2), ('beta_hat', 3)]
    assert [d.stride for d in m.layout.dim] == [2, 3]
    np.testing.assert_array_equal(cv.float64_array_data(m), data)
    assert cv.float64_array_msg(data).layout.dim == []
    with pytest.raises(ValueError, match='describe 4'):
        cv.float64_array_msg(data, [('a', 4)])


def test_recorder_reads_stamps_from_raw_cdr():
    from rclpy.serialization import serialize_message

    from robot_vib_ctrl.ros.recorder_node import cdr_stamp_ns
    ns = 3 * 10**9 + 7
    for msg in (cv.point_msg(ns, np.zeros(3), 'base_link'),
                cv.joint_state_msg(ns, ['a'], np.zeros(1), np.zeros(1), np.zeros(1))):
        assert cdr_stamp_ns(serialize_message(msg)) == ns


def test_controller_never_publishes_a_non_finite_command(context):
    from types import SimpleNamespace

    from robot_vib_ctrl.ros.controller_node import ControllerNode
    node = ControllerNode(context=context, parameter_overrides=[
        Parameter('mode', value='realtime'), Parameter('reference', value='internal')])
    sent = []
    node._pub_cmd = SimpleNamespace(publish=lambda m: sent.append(cv.float64_array_data(m)),
                                    get_subscription_count=lambda: 0)
    node._pub_state = None
    c0 = node._c.copy()
    node._ctrl.step = lambda *a, **k: (SimpleNamespace(qd_c=np.full(5, np.nan)),
                                       np.full(c0.size, np.nan))
    try:
        node._step(10**6, {'js': (np.zeros(5), np.zeros(5)), 'x': np.array([0.2, 0.2, 0.4])})
        assert len(sent) == 1 and np.array_equal(sent[0], np.zeros(5))
        assert node.counters['non_finite_commands'] == 1
        np.testing.assert_array_equal(node._c, c0)        # the NaN estimates are not kept
        assert node.describe_parameter('state_timeout').read_only
        assert node.get_parameter('state_timeout').value == pytest.approx(0.1)
    finally:
        node.destroy_node()


def test_realtime_controller_waits_for_every_input_and_says_which(context):
    from types import SimpleNamespace

    from robot_vib_ctrl.ros.controller_node import ControllerNode
    node = ControllerNode(context=context,
                          parameter_overrides=[Parameter('mode', value='realtime')])
    said, sent = [], []
    node.get_logger = lambda: SimpleNamespace(warn=lambda text, **kw: said.append(text),
                                              info=lambda *a, **kw: None)
    node._pub_cmd = SimpleNamespace(publish=sent.append, get_subscription_count=lambda: 0)
    node._pub_state = None
    js, x = (np.zeros(5), np.zeros(5)), np.array([0.2, 0.2, 0.4])
    try:
        node._input(1_000_000, 'js', js)                   # only joint states so far
        assert sent == [] and node.steps == 0
        assert said[-1].startswith("joint states arrive, but nothing yet on ['/ee_position', "
                                   "'/x_des', '/xd_des']"), said
        node._input(2_000_000, 'x', x)
        node._input(2_000_000, 'x_des', x)
        node._input(2_000_000, 'js', js)
        assert node.steps == 0 and "nothing yet on ['/xd_des']" in said[-1]
        node._input(3_000_000, 'xd_des', np.zeros(3))
        node._input(3_000_000, 'js', js)                   # every input has come: a command
        assert node.steps == 1 and len(sent) == 1 and len(said) == 2
    finally:
        node.destroy_node()


@pytest.fixture
def params_file_context(make_context):
    """Return a context whose nodes get ``--ros-args --params-file config/paper.yaml``."""
    from robot_vib_ctrl.core import resolve_config
    return make_context(['--ros-args', '--params-file', str(resolve_config('paper'))])


def test_params_file_configures_the_controller_with_described_parameters(params_file_context):
    from robot_vib_ctrl.ros.controller_node import ControllerNode
    # the scenario parameter stays 'ros' (varrho0 = 10, theta_hat0 = nominal): the
    # params file (paper: varrho0 = 1, theta_hat0 = 0.5) wins
    node = ControllerNode(context=params_file_context)
    try:
        assert node.get_parameter('scenario').value == 'ros'
        assert node.get_parameter('varrho0').value == 1.0
        assert node.get_parameter('theta_hat0').value == 0.5
        np.testing.assert_array_equal(node._ctrl.P.varrho0, [1.0, 1.0, 1.0])
        assert node.get_parameter('rbf.nodes').value == 7
        for name in ('varrho2', 'lambda1', 'rbf.nodes', 'robot.a', 'projection.beta_max'):
            d = node.describe_parameter(name)
            assert d.description and d.additional_constraints.startswith('type:'), name
        assert not node.describe_parameter('varrho2').read_only
        assert node.describe_parameter('rbf.nodes').read_only          # structural
        assert node.describe_parameter('robot.a').read_only
        # varrho2 > 0 (20), (26): the ROS range is the core's, so 0 is refused by ROS too
        assert 0.0 < node.describe_parameter('varrho2').floating_point_range[0].from_value < 1e-300
        zero = node.set_parameters([Parameter('varrho2', value=0.0)])[0]
        assert not zero.successful
        # a writable gain changes the running law; a bad value or a structural key does not
        assert node.set_parameters([Parameter('varrho2', value=0.02)])[0].successful
        assert node._ctrl.P.varrho2 == 0.02
        bad = node.set_parameters([Parameter('varrho2', value=-1.0)])[0]
        assert not bad.successful and 'out of range' in bad.reason
        assert not node.set_parameters([Parameter('rbf.nodes', value=5)])[0].successful
        wrong = node.set_parameters([Parameter('varpi', value=[0.1, 0.2])])[0]
        assert not wrong.successful and 'varpi' in wrong.reason      # the core's message
        assert node._ctrl.P.varrho2 == 0.02
        assert node.set_parameters([Parameter('varrho0', value=[1.0, 2.0, 3.0])])[0].successful
        np.testing.assert_array_equal(node._ctrl.P.varrho0, [1.0, 2.0, 3.0])
    finally:
        node.destroy_node()


def test_params_file_reaches_the_sim_without_showing_its_hidden_section(params_file_context):
    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    from robot_vib_ctrl.ros.sim_robot_node import SimRobotNode
    sim = SimRobotNode(context=params_file_context)
    ref = ReferenceNode(context=params_file_context)
    try:
        assert sim._robot.sim.physics_dt == pytest.approx(1e-4)   # paper.yaml (ros: 5e-4)
        hidden = ('seed', 'physics_dt', 'inner_loop.K_d', 'vibration.b', 'gamma', 'robot.mass')
        assert not any(sim.has_parameter(k) for k in hidden)
        assert ref.get_parameter('type').value == 'paper'
        assert ref.describe_parameter('transition_time').description
    finally:
        sim.destroy_node()
        ref.destroy_node()


def test_a_wrongly_typed_params_file_value_is_a_clear_error(make_context, tmp_path):
    from robot_vib_ctrl.ros.controller_node import ControllerNode
    from robot_vib_ctrl.ros.runtime import NodeError
    f = tmp_path / 'p.yaml'
    f.write_text('controller:\n  ros__parameters:\n    varrho2: fast\n')
    ctx = make_context(['--ros-args', '--params-file', str(f)])
    with pytest.raises(NodeError, match="^parameter controller.varrho2 must be a number, got "
                                        "'fast'$"):
        ControllerNode(context=ctx)


def test_reference_runs_ahead_in_lockstep_and_takes_clicked_goals(context):
    from types import SimpleNamespace

    from robot_vib_ctrl.core import NODES
    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    lookahead = NODES['reference']['lookahead'].default
    ahead = ReferenceNode(context=context)                  # the default: lookahead periods
    stamps = []
    ahead._pub_x = SimpleNamespace(publish=lambda m: stamps.append(cv.stamp_ns(m.header.stamp)))
    ahead._pub_xd = SimpleNamespace(publish=lambda m: None)
    try:
        ahead._on_clock(cv.clock_msg(0))
        ahead._on_clock(cv.clock_msg(1_000_000))
        assert stamps == [k * 1_000_000 for k in range(lookahead + 2)]
    finally:
        ahead.destroy_node()
    node = ReferenceNode(context=context,
                         parameter_overrides=[Parameter('lookahead', value=1),
                                              Parameter('read_period', value=0.0)])
    sent = []
    node._pub_x = SimpleNamespace(publish=lambda m: sent.append(
        (cv.stamp_ns(m.header.stamp), cv.point_xyz(m))))
    node._pub_xd = SimpleNamespace(publish=lambda m: None)
    ms = 1_000_000
    try:
        node._on_clock(cv.clock_msg(0))
        node._on_clock(cv.clock_msg(ms))
        node._on_clock(cv.clock_msg(ms))                     # repeated: nothing new
        assert [s for s, _ in sent] == [0, ms, 2 * ms]
        x1 = node._ref(1e-3)[0]
        np.testing.assert_allclose(sent[1][1], x1)
        for bad, _why in ((cv.point_msg(0, np.array([np.nan, 0, 0]), 'base_link'), 'finite'),
                          (cv.point_msg(0, np.array([5.0, 0, 0.3]), 'base_link'), 'outside'),
                          (cv.point_msg(0, np.array([0.3, 0, 0.3]), 'world'), 'frame')):
            node._on_clicked(bad)
        assert node.refused == 3 and node._goal is None
        node._on_clicked(cv.point_msg(0, np.array([0.3, 0.1, 0.5]), ''))
        node._on_clock(cv.clock_msg(2 * ms))                 # goal starts at t = 3 ms
        assert sent[-1][0] == 3 * ms
        x_start = node._ref(3e-3)[0]
        np.testing.assert_allclose(sent[-1][1], x_start)       # no jump at the switch
        np.testing.assert_allclose(node._ref(3e-3 + 2.0)[0], [0.3, 0.1, 0.5])
    finally:
        node.destroy_node()


def test_recorder_counts_joint_states_lost_before_it(context, tmp_path):
    from rclpy.serialization import serialize_message

    from robot_vib_ctrl import topics as T
    from robot_vib_ctrl.recording import read_run
    from robot_vib_ctrl.ros.recorder_node import RecorderNode
    node = RecorderNode(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'run'))])
    ms = 1_000_000
    try:
        for k in (0, 1, 2, 5, 6, 9):                          # 3, 4 and 7, 8 never arrived
            js = cv.joint_state_msg(k * ms, ['a'], np.zeros(1), np.zeros(1), np.zeros(1))
            node._on_message(T.JOINT_STATES, serialize_message(js))
        assert node.lost_ticks == 4
    finally:
        node.destroy_node()                                   # closes the run file
    meta = read_run(tmp_path / 'run').metadata['robot_vib_ctrl.recorder']
    assert meta['lost_ticks'] == '4' and meta['ticks'] == '6'


def test_recorder_gets_what_was_written_before_its_readers_matched(context, tmp_path):
    """A writer that matches the recorder's reader late (a discovery race) loses nothing."""
    import time

    from geometry_msgs.msg import PointStamped
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from robot_vib_ctrl import topics as T
    from robot_vib_ctrl.recording import read_run
    from robot_vib_ctrl.ros.recorder_node import RecorderNode
    from robot_vib_ctrl.ros.runtime import COMMAND_PUB_QOS, STATE_PUB_QOS
    ms = 1_000_000
    early = Node('early', context=context)
    pub_x = early.create_publisher(PointStamped, T.X_DES, STATE_PUB_QOS)
    pub_u = early.create_publisher(Float64MultiArray, T.COMMANDS, COMMAND_PUB_QOS)
    pub_js = early.create_publisher(JointState, T.JOINT_STATES, STATE_PUB_QOS)
    for k in range(5):                          # written before the recorder's readers exist
        pub_x.publish(cv.point_msg(k * ms, np.full(3, k), T.BASE_FRAME))
        pub_u.publish(cv.float64_array_msg(np.full(1, float(k))))
    rec = RecorderNode(context=context, parameter_overrides=[
        Parameter('output', value=str(tmp_path / 'run')),
        Parameter('topics', value=[T.JOINT_STATES, T.X_DES, T.COMMANDS])])
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(early)
    ex.add_node(rec)
    try:
        deadline = time.monotonic() + 20
        while T.JOINT_STATES not in rec._subs and time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
        for k in range(5):
            pub_js.publish(cv.joint_state_msg(k * ms, ['a'], np.zeros(1), np.zeros(1),
                                              np.zeros(1)))
        while min(rec._count[t] for t in (T.JOINT_STATES, T.X_DES, T.COMMANDS)) < 5 and \
                time.monotonic() < deadline:
            ex.spin_once(timeout_sec=0.05)
    finally:
        ex.shutdown()
        rec.destroy_node()
        early.destroy_node()
    run = read_run(tmp_path / 'run')
    np.testing.assert_array_equal(run.get(T.X_DES).stamp, np.arange(5) * 1e-3)
    u = run.get(T.COMMANDS)
    np.testing.assert_array_equal(u['data'][:, 0], np.arange(5.0))
    np.testing.assert_array_equal(u.t_ns, np.arange(5) * ms)    # at the i-th joint state


def test_reference_follows_a_clock_that_goes_back(context):
    from types import SimpleNamespace

    from robot_vib_ctrl.ros.reference_node import ReferenceNode
    node = ReferenceNode(context=context,
                         parameter_overrides=[Parameter('lookahead', value=1),
                                              Parameter('read_period', value=0.0)])
    sent = []
    node._pub_x = SimpleNamespace(publish=lambda m: sent.append(cv.stamp_ns(m.header.stamp)))
    node._pub_xd = SimpleNamespace(publish=lambda m: None)
    ms = 1_000_000
    try:
        for k in (0, 1, 2):
            node._on_clock(cv.clock_msg(k * ms))
        node._on_clock(cv.clock_msg(0))                 # a restarted simulation
        node._on_clock(cv.clock_msg(ms))
        assert sent == [0, ms, 2 * ms, 3 * ms, 0, ms, 2 * ms]
    finally:
        node.destroy_node()


@pytest.mark.parametrize('node, args, message', [
    ('controller', ['-p', 'varho2:=0.01'],
     'unknown parameter varho2 of controller (did you mean varrho2?)'),
    ('reference', ['-p', 'omgea:=0.3'], 'unknown parameter omgea of reference (did you mean '
                                        'omega?)'),
    ('sim_robot', ['-p', 'inner_loop.Kd:=100.0'],
     'unknown parameter inner_loop.Kd of sim_robot (did you mean inner_loop.K_d?)'),
    ('sim_robot', ['-p', 'overrides:=[controller.varho2=0.01]'],
     'unknown parameter controller.varho2 (did you mean controller.varrho2?)'),
    ('controller', ['-p', 'varrho2:=-1.0'], 'parameter controller.varrho2 must be > 0, got -1.0'),
    ('sim_robot', ['-p', 'watchdog_timeout:=-1.0'],
     'parameter watchdog_timeout must be in [0, 60], got -1.0'),
    ('reference', ['-p', 'lookahead:=0'], 'parameter lookahead must be in [1, 90], got 0'),
    ('recorder', [], 'parameter output is required'),
])
def test_a_node_refuses_an_unknown_or_bad_parameter_with_one_line(node_process, tmp_path, node,
                                                                    args, message):
    """Rclpy ignores -p/--params-file names a node does not declare: the nodes do not."""
    p = node_process(node, *args)
    assert p.wait(timeout=60) == 1
    log = (tmp_path / f'{node}.log').read_text()
    assert message in log, log
    assert 'Traceback' not in log
