"""
Offline runs: a scenario through the core closed loop, recorded to the run file.

The run file holds the same topics and message types as a ROS recording
(:mod:`robot_vib_ctrl.topics`), plus the full configuration as MCAP metadata.
"""

import datetime as _dt
import json
from pathlib import Path

from . import topics as T
from .core import (
    describe,
    load_scenario,
    Measurement,
    PluginError,
    robot_description,
    run_metadata,
    run_metrics,
    RunData,
    section,
    simulate,
)
from .recording import RunTransforms, RunWriter, TrackingError
from .stamps import seconds_to_ns


class RunFileSink:
    """
    Writes every recorded tick of the closed loop as ROS messages into a :class:`RunWriter`.

    With ``transforms`` (a :class:`RunTransforms` on the same writer) also what a 3D viewer
    needs: ``/robot_description`` and ``/tf_static`` at the first tick, ``/tf`` at its rate;
    with ``error`` (a :class:`TrackingError` on it) ``/x_error`` at its rate.
    """

    def __init__(self, writer: RunWriter, joints, labels, ground_truth: bool = True,
                 transforms: RunTransforms | None = None, error: TrackingError | None = None):
        self.w, self.joints, self.labels, self.gt = writer, list(joints), labels, ground_truth
        self.tf, self.error = transforms, error

    def tick(self, m: Measurement, qd_c, x_des, xd_des, c) -> None:
        """Write one sample of every topic, stamped with simulation time."""
        w, ns = self.w, seconds_to_ns(m.t)
        w.write_joint_state(T.JOINT_STATES, ns, self.joints, m.q, m.qd, m.effort)
        tf = self.tf
        if tf is not None:
            tf.start(ns)
            if tf.joint_state_due(ns):
                tf.joint_state(ns, m.q)
            if tf.x_des_due(ns):
                tf.x_des(ns, x_des)
        if self.error is not None:
            self.error.x_des(ns, x_des)
            self.error.x(ns, m.x)
        w.write_float64_array(T.COMMANDS, ns, qd_c)
        w.write_point(T.EE_POSITION, ns, T.BASE_FRAME, m.x)
        w.write_point(T.X_DES, ns, T.BASE_FRAME, x_des)
        w.write_vector3(T.XD_DES, ns, T.BASE_FRAME, xd_des)
        if self.labels:
            w.write_float64_array(T.ADAPTIVE_STATE, ns, c, labels=self.labels)
        if self.gt:
            w.write_vector3(T.GT_BASE_ACCELERATION, ns, T.BASE_FRAME, m.xi)
            w.write_point(T.GT_EE_POSITION, ns, T.BASE_FRAME, m.x_true)

    def mode(self, t: float, mode: str) -> None:
        """Write the robot mode at t = 0 and at each change (``/sim_robot/robot_mode``)."""
        self.w.write_string(T.ROBOT_MODE, seconds_to_ns(t), mode)


def default_run_dir(config: str, seed: int) -> Path:
    """``runs/<config>-s<seed>-<UTC time>``: never an existing run."""
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime('%Y%m%dT%H%M%S')
    base = Path('runs') / f'{Path(str(config)).stem}-s{seed}-{stamp}'
    path, k = base, 1
    while path.exists():
        path, k = base.with_name(f'{base.name}-{k}'), k + 1
    return path


def run_scenario(config: str, overrides: list[str] | None = None, *, seed: int | None = None,
                 out: Path | None = None, record: bool = True, ground_truth: bool = True,
                 overwrite: bool = False, progress=None) -> tuple[RunData, dict, Path | None]:
    """
    Load, simulate and record a scenario.

    Returns the in-memory result, its metrics and the run directory (None if not recorded).
    """
    scenario = load_scenario(config, overrides)
    if not record:
        result = simulate(scenario, seed=seed, progress=progress)
        return result, run_metrics(result), None
    out = Path(out) if out is not None else default_run_dir(
        config, scenario['sim_robot'].get('seed', 0) if seed is None else seed)
    from .core import scenario_controller
    ctrl = scenario_controller(scenario)
    labels, joints = ctrl.labels(), list(ctrl.joints)
    urdf = robot_description(describe(section(scenario['sim_robot'], 'robot'),
                                      'sim_robot.robot.'))
    with RunWriter(out, metadata={T.RUN_METADATA: run_metadata(scenario, seed)},
                   overwrite=overwrite) as writer:
        sink = RunFileSink(writer, joints, labels, ground_truth,
                           RunTransforms(urdf, joints, writer), TrackingError(writer))
        try:
            result = simulate(scenario, seed=seed, sink=sink, progress=progress)
        except PluginError as exc:        # the file closes with what was recorded
            raise PluginError(f'{exc}; the run up to then is in {out}') from None
        metrics = run_metrics(result)
        writer.add_metadata('robot_vib_ctrl.metrics', {'offline': json.dumps(metrics)})
        firmware = result.info.get('firmware') or {}
        if 'limited_periods' in firmware:
            writer.add_metadata(T.FIRMWARE_METADATA, {
                'limited_periods': str(int(firmware['limited_periods'])),
                'faults': json.dumps(list(firmware['faults']))})
    return result, metrics, out
