"""
Run recording format of robot_vib_ctrl.

A run is a rosbag2 directory holding ``metadata.yaml`` and one MCAP file
(profile 'ros2', 'ros2msg' schemas, CDR messages), readable by ``ros2 bag``,
Foxglove and ``rosbags``. No ROS installation is needed: write with
:class:`RunWriter`, read into numpy arrays with :func:`read_run`.  A write that fails (full
disk) raises :class:`RunWriteError`, whose one-line message tells how to :func:`recover` it.
"""

from .encoders import (
    FLOAT64_MULTI_ARRAY,
    Float64ArrayEncoder,
    JOINT_STATE,
    JointStateEncoder,
    POINT_STAMPED,
    PointStampedEncoder,
    TF_MESSAGE,
    TFMessageEncoder,
    VECTOR3_STAMPED,
    Vector3StampedEncoder,
)
from .reader import find_mcap, read_run, Run, RunFileError, TopicData
from .recover import recover, RecoverReport
from .transforms import (
    Decimator,
    DEFAULT_TF_RATE,
    RunTransforms,
    TF,
    TF_STATIC,
    TrackingError,
    X_DES_FRAME,
)
from .writer import (
    check_run_dir,
    DEFAULT_CHUNK_SIZE,
    message_definition,
    os_error_reason,
    recover_command,
    RunWriteError,
    RunWriter,
    string_cdr,
)

__all__ = [
    'DEFAULT_CHUNK_SIZE',
    'DEFAULT_TF_RATE',
    'Decimator',
    'RunTransforms',
    'TrackingError',
    'string_cdr',
    'TF',
    'TF_MESSAGE',
    'TF_STATIC',
    'TFMessageEncoder',
    'X_DES_FRAME',
    'FLOAT64_MULTI_ARRAY',
    'Float64ArrayEncoder',
    'JOINT_STATE',
    'JointStateEncoder',
    'POINT_STAMPED',
    'PointStampedEncoder',
    'Run',
    'RunFileError',
    'RunWriteError',
    'RunWriter',
    'TopicData',
    'check_run_dir',
    'VECTOR3_STAMPED',
    'Vector3StampedEncoder',
    'find_mcap',
    'message_definition',
    'os_error_reason',
    'read_run',
    'recover',
    'recover_command',
    'RecoverReport',
]
