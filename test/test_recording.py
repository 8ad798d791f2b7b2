"""Tests of robot_vib_ctrl.recording (run format: rosbag2 directory with one MCAP file)."""

import io
import os

from mcap.reader import make_reader
from mcap.records import Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import numpy as np
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
import yaml

from robot_vib_ctrl.recording import (
    FLOAT64_MULTI_ARRAY,
    Float64ArrayEncoder,
    JOINT_STATE,
    JointStateEncoder,
    message_definition,
    POINT_STAMPED,
    PointStampedEncoder,
    read_run,
    RunFileError,
    RunWriter,
    VECTOR3_STAMPED,
    Vector3StampedEncoder,
)

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
T0 = 1_700_000_000_123_456_789
NAMES = ['j1', 'joint_2', 'abc', 'abcd', 'e']
LABELS = [('theta_hat', 4), ('beta_hat', 1), ('Theta_hat', 28), ('Upsilon_hat', 25)]


def decode_both(msgtype, data):
    """Decode CDR bytes with mcap_ros2 and with rosbags."""
    schema = Schema(
        id=1, name=msgtype, encoding='ros2msg', data=message_definition(msgtype).encode())
    decoder = DecoderFactory().decoder_for('cdr', schema)
    return decoder(data), TYPESTORE.deserialize_cdr(data, msgtype)


def check_stamp(header, stamp_ns):
    assert header.stamp.sec == stamp_ns // 10**9
    assert header.stamp.nanosec == stamp_ns % 10**9


def check_bytes_canonical(msgtype, data, decoded):
    """Re-serialising the rosbags message gives the same bytes."""
    assert data[:4] == b'\x00\x01\x00\x00'
    assert TYPESTORE.serialize_cdr(decoded, msgtype) == data


@pytest.mark.parametrize('names, counts, frame_id', [
    (NAMES, (5, 5, 5), ''),
    (['a', 'bb', 'ccc'], (3, 3, 0), 'x'),
    (['odd_name'], (1, 0, 1), 'base_link'),
    (['abcd', 'efgh'], (0, 0, 0), 'abc'),
    ([], (0, 0, 0), ''),
])
@pytest.mark.parametrize('stamp_ns', [T0, 0, -1])
def test_joint_state_encoder_matches_decoders(names, counts, frame_id, stamp_ns):
    rng = np.random.default_rng(1)
    values = [rng.normal(size=c) for c in counts]
    data = JointStateEncoder(names, frame_id).encode(stamp_ns, *values)
    for msg in decode_both(JOINT_STATE, data):
        check_stamp(msg.header, stamp_ns)
        assert msg.header.frame_id == frame_id
        assert list(msg.name) == names
        for field, expected in zip(('position', 'velocity', 'effort'), values, strict=True):
            np.testing.assert_array_equal(np.asarray(getattr(msg, field), float), expected)
    check_bytes_canonical(JOINT_STATE, data, msg)


def test_joint_state_encoder_accepts_lists_and_rejects_bad_lengths():
    encoder = JointStateEncoder(NAMES)
    values = [0.5, -1.0, 2.0, 3.0, 4.0]
    assert encoder.encode(T0, values, values, []) == encoder.encode(
        T0, np.array(values), np.array(values), np.array([]))
    with pytest.raises(ValueError, match='5 values'):
        encoder.encode(T0, values[:4], values, values)


@pytest.mark.parametrize('labels, count', [
    (None, 0), (None, 1), (None, 5), (LABELS, 58), ([('a', 1), ('bcd', 2)], 3)])
def test_float64_array_encoder_matches_decoders(labels, count):
    values = np.linspace(-1.0, 2.0, count)
    data = Float64ArrayEncoder(labels).encode(values)
    expected_dims = [(label, size, size) for label, size in labels or []]
    for msg in decode_both(FLOAT64_MULTI_ARRAY, data):
        assert [(d.label, d.size, d.stride) for d in msg.layout.dim] == expected_dims
        assert msg.layout.data_offset == 0
        np.testing.assert_array_equal(np.asarray(msg.data, float), values)
    check_bytes_canonical(FLOAT64_MULTI_ARRAY, data, msg)


def test_float64_array_encoder_rejects_length_not_matching_labels():
    with pytest.raises(ValueError, match='58'):
        Float64ArrayEncoder(LABELS).encode(np.zeros(57))


@pytest.mark.parametrize('encoder_cls, msgtype, attr', [
    (PointStampedEncoder, POINT_STAMPED, 'point'),
    (Vector3StampedEncoder, VECTOR3_STAMPED, 'vector')])
@pytest.mark.parametrize('frame_id', ['', 'a', 'ab', 'abc', 'base_link', 'world_frame'])
def test_xyz_stamped_encoders_match_decoders(encoder_cls, msgtype, attr, frame_id):
    xyz = (0.25, -1.5, 1e-300)
    data = encoder_cls(frame_id).encode(T0, np.array(xyz))
    for msg in decode_both(msgtype, data):
        check_stamp(msg.header, T0)
        assert msg.header.frame_id == frame_id
        value = getattr(msg, attr)
        assert (value.x, value.y, value.z) == xyz
    check_bytes_canonical(msgtype, data, msg)


def write_sample_run(path, ticks=50, **kwargs):
    """Write a small run with every fixed type; return the values written."""
    rng = np.random.default_rng(0)
    values = {
        'stamps': [T0 + i * 1_000_000 for i in range(ticks)],
        'q': rng.normal(size=(ticks, 5)),
        'qd': rng.normal(size=(ticks, 5)),
        'tau': rng.normal(size=(ticks, 5)),
        'cmd': rng.normal(size=(ticks, 5)),
        'x': rng.normal(size=(ticks, 3)),
        'adaptive': rng.normal(size=(ticks, 58)),
    }
    with RunWriter(path, **kwargs) as writer:
        for i, stamp in enumerate(values['stamps']):
            writer.write_joint_state(
                '/joint_states', stamp, NAMES, values['q'][i], values['qd'][i], values['tau'][i])
            writer.write_float64_array(
                '/forward_velocity_controller/commands', stamp, values['cmd'][i])
            writer.write_point('/ee_position', stamp, 'base_link', values['x'][i])
            writer.write_vector3('/xd_des', stamp + 7, 'world', values['x'][i] * 2)
            writer.write_float64_array(
                '/controller/adaptive_state', stamp, values['adaptive'][i], LABELS)
    return values


def test_round_trip_fixed_types(tmp_path):
    path = tmp_path / 'run'
    values = write_sample_run(path)
    run = read_run(path)
    stamps = np.array(values['stamps'])
    assert sorted(run.topics) == sorted([
        '/joint_states', '/forward_velocity_controller/commands', '/ee_position', '/xd_des',
        '/controller/adaptive_state'])

    js = run.get('/joint_states')
    assert js.msgtype == JOINT_STATE and js.names == NAMES and js.messages is None
    np.testing.assert_array_equal(js.t_ns, stamps)
    np.testing.assert_array_equal(js.t, stamps / 1e9)
    np.testing.assert_array_equal(js.stamp, stamps / 1e9)
    for field, key in [('position', 'q'), ('velocity', 'qd'), ('effort', 'tau')]:
        assert js[field].shape == (50, 5)
        np.testing.assert_array_equal(js[field], values[key])

    cmd = run.get('/forward_velocity_controller/commands')
    assert cmd.labels == [] and cmd.frame_id is None
    np.testing.assert_array_equal(cmd['data'], values['cmd'])
    np.testing.assert_array_equal(cmd.stamp, cmd.t)

    ee = run.get('/ee_position')
    assert ee.msgtype == POINT_STAMPED and ee.frame_id == 'base_link'
    np.testing.assert_array_equal(ee['data'], values['x'])

    xd = run.get('/xd_des')
    assert xd.msgtype == VECTOR3_STAMPED and xd.frame_id == 'world'
    np.testing.assert_array_equal(xd['data'], values['x'] * 2)
    np.testing.assert_array_equal(xd.t_ns, stamps + 7)

    adaptive = run.get('/controller/adaptive_state')
    assert adaptive.labels == LABELS
    np.testing.assert_array_equal(adaptive['data'], values['adaptive'])
    np.testing.assert_array_equal(adaptive.segment('beta_hat'), values['adaptive'][:, 4:5])
    np.testing.assert_array_equal(adaptive.segment('Upsilon_hat'), values['adaptive'][:, 33:])


def test_fast_decoders_agree_with_generic_decoder(tmp_path):
    path = tmp_path / 'run'
    write_sample_run(path, ticks=20)
    run = read_run(path)
    seen = dict.fromkeys(run.topics, 0)
    with open(path / 'run_0.mcap', 'rb') as stream:
        decoded = list(make_reader(stream, decoder_factories=[DecoderFactory()])
                       .iter_decoded_messages())
    for _, channel, message, ros in decoded:
        data = run.get(channel.topic)
        i = seen[channel.topic]
        seen[channel.topic] += 1
        assert data.t_ns[i] == message.log_time
        if data.msgtype == JOINT_STATE:
            assert data.names == list(ros.name)
            for field in ('position', 'velocity', 'effort'):
                np.testing.assert_array_equal(data[field][i], getattr(ros, field))
        elif data.msgtype == FLOAT64_MULTI_ARRAY:
            assert data.labels == [(d.label, d.size) for d in ros.layout.dim]
            np.testing.assert_array_equal(data['data'][i], ros.data)
        else:
            xyz = ros.point if data.msgtype == POINT_STAMPED else ros.vector
            np.testing.assert_array_equal(data['data'][i], [xyz.x, xyz.y, xyz.z])
        if data.msgtype != FLOAT64_MULTI_ARRAY:
            assert data.frame_id == ros.header.frame_id
            stamp = ros.header.stamp
            assert data.stamp[i] == (stamp.sec * 10**9 + stamp.nanosec) / 1e9
    assert all(count == 20 for count in seen.values())


def test_layout_change_falls_back_to_generic_messages(tmp_path):
    path = tmp_path / 'run'
    with RunWriter(path) as writer:
        writer.write_joint_state('/js', T0, ['a', 'b'], [1.0, 2.0], [], [])
        writer.write_joint_state('/js', T0 + 1, ['a', 'c'], [3.0, 4.0], [], [])
        writer.write_float64_array('/cmd', T0, [1.0])
        writer.write_float64_array('/cmd', T0 + 1, [1.0, 2.0])
    run = read_run(path)
    js, cmd = run.get('/js'), run.get('/cmd')
    assert js.fields == {} and [list(m.name) for m in js.messages] == [['a', 'b'], ['a', 'c']]
    np.testing.assert_array_equal(js.stamp, [T0 / 1e9, (T0 + 1) / 1e9])
    assert [list(m.data) for m in cmd.messages] == [[1.0], [1.0, 2.0]]
    with pytest.raises(KeyError, match='fields: \\[\\]'):
        js['position']


def test_generic_raw_write_of_other_types(tmp_path):
    path = tmp_path / 'run'
    string = TYPESTORE.types['std_msgs/msg/String']
    pose_stamped = TYPESTORE.types['geometry_msgs/msg/PoseStamped']
    header = TYPESTORE.types['std_msgs/msg/Header']
    time_msg = TYPESTORE.types['builtin_interfaces/msg/Time']
    pose = TYPESTORE.types['geometry_msgs/msg/Pose']
    point = TYPESTORE.types['geometry_msgs/msg/Point']
    quat = TYPESTORE.types['geometry_msgs/msg/Quaternion']
    with RunWriter(path) as writer:
        for i, text in enumerate(['idle', 'running']):
            data = TYPESTORE.serialize_cdr(string(data=text), 'std_msgs/msg/String')
            writer.write('/robot_mode', 'std_msgs/msg/String', T0 + i, data,
                         publish_time_ns=T0 - 5)
        msg = pose_stamped(header(time_msg(sec=12, nanosec=34), 'map'),
                           pose(point(1.0, 2.0, 3.0), quat(0.0, 0.0, 0.0, 1.0)))
        writer.write('/pose', 'geometry_msgs/msg/PoseStamped', T0,
                     TYPESTORE.serialize_cdr(msg, 'geometry_msgs/msg/PoseStamped'))
    run = read_run(path)
    mode = run.get('/robot_mode')
    assert mode.msgtype == 'std_msgs/msg/String' and mode.fields == {}
    assert [m.data for m in mode.messages] == ['idle', 'running']
    np.testing.assert_array_equal(mode.stamp, mode.t)
    pose_data = run.get('/pose')
    assert pose_data.messages[0].pose.position.y == 2.0
    np.testing.assert_array_equal(pose_data.stamp, [12 + 34e-9])
    with open(path / 'run_0.mcap', 'rb') as stream:
        publish = [m.publish_time for _, c, m in make_reader(stream).iter_messages('/robot_mode')]
    assert publish == [T0 - 5, T0 - 5]


def test_writer_rejects_unknown_type_and_type_conflict(tmp_path):
    with RunWriter(tmp_path / 'run') as writer:
        with pytest.raises(ValueError, match='foo_msgs/msg/Bar'):
            writer.write('/x', 'foo_msgs/msg/Bar', T0, b'\x00\x01\x00\x00')
        writer.write_point('/p', T0, 'base_link', [1.0, 2.0, 3.0])
        with pytest.raises(ValueError, match='geometry_msgs/msg/PointStamped'):
            writer.write_vector3('/p', T0, 'base_link', [1.0, 2.0, 3.0])


def test_metadata_round_trip(tmp_path):
    path = tmp_path / 'run'
    config = {'controller': 'adaptive', 'gain': '2.5'}
    with RunWriter(path, metadata={'robot_vib_ctrl.run': config}) as writer:
        writer.add_metadata('robot_vib_ctrl.result', {'status': 'ok'})
        with pytest.raises(TypeError):
            writer.add_metadata('bad', {'n': 1})
        writer.write_point('/p', T0, 'base_link', [1.0, 2.0, 3.0])
    assert read_run(path).metadata == {
        'robot_vib_ctrl.run': config, 'robot_vib_ctrl.result': {'status': 'ok'}}


def test_topic_filter_and_time_range(tmp_path):
    path = tmp_path / 'run'
    values = write_sample_run(path, ticks=100)
    stamps = np.array(values['stamps'])

    run = read_run(path, topics=['/ee_position', '/joint_states'])
    assert sorted(run.topics) == ['/ee_position', '/joint_states']
    assert sorted(read_run(path, topics='/xd_des').topics) == ['/xd_des']

    run = read_run(path, start_ns=int(stamps[10]), end_ns=int(stamps[20]))
    ee = run.get('/ee_position')
    np.testing.assert_array_equal(ee.t_ns, stamps[10:20])
    np.testing.assert_array_equal(ee['data'], values['x'][10:20])
    np.testing.assert_array_equal(run.get('/joint_states')['velocity'], values['qd'][10:20])

    empty = read_run(path, start_ns=int(stamps[-1]) + 10**9)
    assert len(empty.get('/ee_position')) == 0
    assert empty.get('/ee_position')['data'].shape == (0, 3)
    assert empty.get('/joint_states')['position'].shape == (0, 0)

    with pytest.raises(KeyError, match='/ee_position'):
        read_run(path, topics=['/nope'])
    with pytest.raises(KeyError, match='/joint_states'):
        run.get('/nope')


def test_messages_are_returned_in_log_time_order(tmp_path):
    path = tmp_path / 'run'
    with RunWriter(path) as writer:
        for k in (3, 1, 2):
            writer.write_point('/p', T0 + k, 'base_link', [k, 0.0, 0.0])
    ee = read_run(path).get('/p')
    np.testing.assert_array_equal(ee.t_ns, T0 + np.array([1, 2, 3]))
    np.testing.assert_array_equal(ee['data'][:, 0], [1.0, 2.0, 3.0])


def test_rosbag2_metadata_and_rosbags_reader(tmp_path):
    path = tmp_path / 'run'
    values = write_sample_run(path, ticks=30)
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['version'] == 9 and info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy' and info['relative_file_paths'] == ['run_0.mcap']
    assert info['message_count'] == 150
    assert info['starting_time']['nanoseconds_since_epoch'] == T0
    assert info['duration']['nanoseconds'] == 29 * 1_000_000 + 7
    assert info['files'][0]['message_count'] == 150

    with Reader(path) as reader:
        counts = {c.topic: (c.msgtype, c.msgcount) for c in reader.connections}
        assert counts == {
            '/joint_states': (JOINT_STATE, 30),
            '/forward_velocity_controller/commands': (FLOAT64_MULTI_ARRAY, 30),
            '/ee_position': (POINT_STAMPED, 30),
            '/xd_des': (VECTOR3_STAMPED, 30),
            '/controller/adaptive_state': (FLOAT64_MULTI_ARRAY, 30),
        }
        assert reader.message_count == 150
        read = dict.fromkeys(counts, 0)
        for connection, timestamp, data in reader.messages():
            msg = TYPESTORE.deserialize_cdr(data, connection.msgtype)
            i = read[connection.topic]
            read[connection.topic] += 1
            if connection.topic == '/joint_states':
                np.testing.assert_array_equal(msg.position, values['q'][i])
                assert timestamp == values['stamps'][i]
    assert read == dict.fromkeys(counts, 30)


def test_overwrite_refusal(tmp_path):
    path = tmp_path / 'run'
    write_sample_run(path, ticks=2)
    with pytest.raises(ValueError, match=str(path)):
        RunWriter(path)
    (path / 'notes.txt').write_text('keep me')
    write_sample_run(path, ticks=3, overwrite=True)
    assert len(read_run(path).get('/ee_position')) == 3
    assert (path / 'notes.txt').read_text() == 'keep me'
    with pytest.raises(ValueError, match='not a directory'):
        RunWriter(path / 'notes.txt')


def test_close_is_idempotent_and_write_after_close_fails(tmp_path):
    writer = RunWriter(tmp_path / 'run')
    writer.write_point('/p', T0, 'base_link', [1.0, 2.0, 3.0])
    writer.close()
    writer.close()
    with pytest.raises(ValueError, match='closed'):
        writer.write_point('/p', T0, 'base_link', [1.0, 2.0, 3.0])
    assert len(read_run(tmp_path / 'run').get('/p')) == 1


def test_exception_inside_context_still_leaves_a_complete_run(tmp_path):
    path = tmp_path / 'run'
    with pytest.raises(RuntimeError):
        with RunWriter(path) as writer:
            writer.write_point('/p', T0, 'base_link', [1.0, 2.0, 3.0])
            raise RuntimeError('simulation failed')
    assert len(read_run(path).get('/p')) == 1
    assert (path / 'metadata.yaml').exists()


def test_finished_chunks_reach_the_file_before_close(tmp_path):
    """What a SIGKILL leaves behind: every finished chunk, without the writer closing."""
    path = tmp_path / 'run'
    chunk_size = 16 * 1024
    writer = RunWriter(path, chunk_size=chunk_size)
    count = 2000
    for i in range(count):
        writer.write_float64_array('/a', T0 + i, np.full(20, float(i)))
    on_disk = (path / 'run_0.mcap').read_bytes()
    recovered = []
    try:
        for record in StreamReader(io.BytesIO(on_disk)).records:
            if isinstance(record, Message):
                recovered.append(record.log_time)
    except Exception:  # noqa: B902 (the stream ends mid-record or without footer)
        pass
    per_chunk = chunk_size // (20 * 8 + 40)
    assert recovered == [T0 + i for i in range(len(recovered))]
    assert count - len(recovered) <= per_chunk + 1
    writer.close()


def test_run_file_errors(tmp_path):
    with pytest.raises(RunFileError, match='no such'):
        read_run(tmp_path / 'missing')
    text = tmp_path / 'notes.mcap'
    text.write_text('hello, this is not an MCAP file\n' * 10)
    with pytest.raises(RunFileError, match='not an MCAP file'):
        read_run(text)
    (tmp_path / 'empty_dir').mkdir()
    with pytest.raises(RunFileError, match='found 0'):
        read_run(tmp_path / 'empty_dir')

    path = tmp_path / 'run'
    write_sample_run(path, ticks=20)
    mcap = (path / 'run_0.mcap').read_bytes()
    for cut in (10, len(mcap) // 2, len(mcap) - 1):
        truncated = tmp_path / f'truncated_{cut}.mcap'
        truncated.write_bytes(mcap[:cut])
        with pytest.raises(RunFileError, match='truncated'):
            read_run(truncated)
    assert os.path.getsize(path / 'run_0.mcap') == len(mcap)


def test_unclosed_run_is_reported_as_truncated(tmp_path):
    path = tmp_path / 'run'
    writer = RunWriter(path, chunk_size=1024)
    for i in range(200):
        writer.write_point('/p', T0 + i, 'base_link', [1.0, 2.0, 3.0])
    with pytest.raises(RunFileError, match='truncated'):
        read_run(path)
    writer.close()
