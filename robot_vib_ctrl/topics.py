"""Topic names and message types of the public interface and of the run file (one place)."""

from .core import LABELS as _TICK_STATS_LABELS

JOINT_STATES = '/joint_states'
COMMANDS = '/forward_velocity_controller/commands'
EE_POSITION = '/ee_position'
X_DES = '/x_des'
#: the tracking error x - x_des, derived by the recorder (run files and the live view)
X_ERROR = '/x_error'
XD_DES = '/xd_des'
ADAPTIVE_STATE = '/controller/adaptive_state'
GT_BASE_ACCELERATION = '/sim_robot/ground_truth/base_acceleration'
GT_EE_POSITION = '/sim_robot/ground_truth/ee_position'
#: realtime only: per-tick command freshness, in batches (docs/interfaces.md)
TICK_STATS = '/sim_robot/tick_stats'
#: the robot's mode (RUNNING, DECELERATING: <reason>, FAULT: <reason>), latched
ROBOT_MODE = '/sim_robot/robot_mode'
#: service (std_srvs/Trigger) that clears a fault
RESET = '/sim_robot/reset'
#: the robot's URDF (std_msgs/String), latched: transient local, depth 1, as
#: robot_state_publisher publishes it
ROBOT_DESCRIPTION = '/robot_description'

TYPES = {
    JOINT_STATES: 'sensor_msgs/msg/JointState',
    COMMANDS: 'std_msgs/msg/Float64MultiArray',
    EE_POSITION: 'geometry_msgs/msg/PointStamped',
    X_DES: 'geometry_msgs/msg/PointStamped',
    XD_DES: 'geometry_msgs/msg/Vector3Stamped',
    ADAPTIVE_STATE: 'std_msgs/msg/Float64MultiArray',
    GT_BASE_ACCELERATION: 'geometry_msgs/msg/Vector3Stamped',
    GT_EE_POSITION: 'geometry_msgs/msg/PointStamped',
    TICK_STATS: 'std_msgs/msg/Float64MultiArray',
    ROBOT_MODE: 'std_msgs/msg/String',
}

#: segments of a /sim_robot/tick_stats batch, one value per measured tick each
TICK_STATS_LABELS = _TICK_STATS_LABELS

#: frame of every task-space quantity
BASE_FRAME = 'base_link'

#: MCAP metadata record holding a run's configuration
RUN_METADATA = 'robot_vib_ctrl.run'
#: MCAP metadata of an offline run: its firmware's counters (limited periods, faults)
FIRMWARE_METADATA = 'robot_vib_ctrl.firmware'

#: the end of the sim's log line when its protective stop is complete (FAULT, brakes engaged);
#: a launch that lost a loop node waits for it before it stops the robot
FAULT_HOLD_TEXT = 'brakes engaged, holding the stop pose'
