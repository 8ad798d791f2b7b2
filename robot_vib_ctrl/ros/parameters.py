"""
A scenario section as ROS parameters, from the core's schema.

The schema is :mod:`robot_vib_ctrl.core.schema`.  The parameters are declared with descriptors,
loadable with ``--ros-args --params-file config/<scenario>.yaml`` (the scenario files are in
the ``node: ros__parameters:`` form, nested keys become dotted names such as ``rbf.nodes``).

Precedence, lowest first: the ``scenario`` file, its ``overrides`` strings, then the node's ROS
parameter overrides (``--params-file``, ``-p``).  Every key of the section's schema is declared,
with the scenario's value, else the schema's default, else only its type, so ``ros2 param
describe`` documents all of them.  Types, ranges and choices are the schema's: a value the
core would refuse is refused here with the same message, at start and at runtime.
"""

import sys
from typing import Any, Callable, Mapping

from rcl_interfaces.msg import ParameterType, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from ..core.schema import check_section, check_value, flatten, Param, REQUIRED, TABLES, unflatten
from .runtime import descriptor, given_overrides, NodeError

_TYPES = {'float': ParameterType.PARAMETER_DOUBLE, 'int': ParameterType.PARAMETER_INTEGER,
          'bool': ParameterType.PARAMETER_BOOL, 'str': ParameterType.PARAMETER_STRING,
          'strs': ParameterType.PARAMETER_STRING_ARRAY}
_PTYPES = {'float': Parameter.Type.DOUBLE, 'int': Parameter.Type.INTEGER,
           'bool': Parameter.Type.BOOL, 'str': Parameter.Type.STRING,
           'strs': Parameter.Type.STRING_ARRAY}
#: what a ROS user writes for each schema type
_ROS_TYPE = {'float': 'double', 'int': 'integer', 'bool': 'bool', 'str': 'string',
             'strs': 'string[]', 'floats': 'double or double[]',
             'str|floats': 'string, double or double[]'}


def _ros_range(spec: Param) -> tuple[float, float] | None:
    """
    Return the descriptor range of a number.

    The range is inclusive in ROS, so a strict bound moves to the next representable number
    (``> 0`` refuses 0 in ``ros2 param set`` too).
    """
    if spec.low is None and spec.high is None:
        return None
    import math
    low = -sys.float_info.max if spec.low is None else float(spec.low)
    if spec.strict and spec.low is not None:
        low = math.nextafter(low, math.inf)
    high = sys.float_info.max if spec.high is None else float(spec.high)
    return low, high


def _ros_value(value, spec: Param):
    """Return a scenario value as ROS types it (YAML ``3`` for a double is 3.0)."""
    if spec.type in ('float', 'floats', 'str|floats') and not isinstance(value, (str, bool)):
        if isinstance(value, (list, tuple)):
            return [float(v) for v in value]
        return float(value)
    if isinstance(value, tuple):
        return list(value)
    return value


def schema_descriptor(section: str, key: str, spec: Param):
    """Return the ParameterDescriptor of one schema entry."""
    dynamic = spec.type not in _TYPES
    rng = _ros_range(spec) if spec.type in ('float', 'floats', 'int') else None
    d = descriptor(spec.describe(), read_only=not spec.writable,
                   type_=None if dynamic else _TYPES[spec.type],
                   float_range=rng if spec.type in ('float', 'floats') else None,
                   int_range=(int(max(rng[0], -2**62)), int(min(rng[1], 2**62)))
                   if rng and spec.type == 'int' else None,
                   constraints=f'type: {_ROS_TYPE[spec.type]}; {section}.{key}')
    d.dynamic_typing = dynamic
    return d


def _refusal(node, where: str, key: str, spec: Param, exc: Exception) -> str:
    """
    Return the one line for a ROS override the declaration refused.

    The line is the schema's own message (range, choices) where it has one, else the type ROS
    expected.
    """
    given = given_overrides(node).get(key)
    try:
        check_value(f'{where}.{key}', spec, given)
    except ValueError as why:
        return str(why)
    kind = 'expecting' if isinstance(exc, InvalidParameterTypeException) else 'refused:'
    return (f'parameter {key} of {where} must be {_ROS_TYPE[spec.type]}, got {given!r} '
            f'({kind} {type(exc).__name__})')


class SectionParameters:
    """
    Declare one scenario section on a node and keep its effective values.

    ``values`` is the flat mapping after the ROS overrides.  With ``on_change`` writable
    parameters may be set while the node runs: ``on_change(new_values)`` either applies them
    or raises ``ValueError`` (the change is then refused with that message).
    """

    def __init__(self, node, section: Mapping[str, Any], where: str,
                 on_change: Callable[[dict], None] | None = None):
        self.node, self.where, self.on_change = node, where, on_change
        table = TABLES[where]
        given = flatten(section)
        self.values: dict[str, Any] = {}
        self.specs = table
        for key, spec in table.items():
            value = given.get(key)
            if value is None and spec.default is not REQUIRED:
                value = spec.default
            dynamic = spec.type not in _TYPES
            if value is None or value == []:
                default = None if dynamic else _PTYPES[spec.type]
            else:
                default = _ros_value(value, spec)
            try:
                p = node.declare_parameter(key, default, schema_descriptor(where, key, spec))
            except (InvalidParameterTypeException, InvalidParameterValueException,
                    TypeError) as exc:
                raise NodeError(_refusal(node, where, key, spec, exc)) from None
            if p.type_ != Parameter.Type.NOT_SET:
                self.values[key] = p.value
            elif value == []:
                self.values[key] = []
        try:
            check_section(where, unflatten(self.values))
        except ValueError as exc:
            raise NodeError(str(exc)) from None
        if on_change is not None:
            node.add_on_set_parameters_callback(self._on_set)

    @property
    def section(self) -> dict[str, Any]:
        """The effective section, nested as the core reads it."""
        return unflatten(self.values)

    def _on_set(self, params) -> SetParametersResult:
        mine = [p for p in params if p.name in self.specs]
        if not mine:
            return SetParametersResult(successful=True)
        new = dict(self.values)
        try:
            for p in mine:
                check_value(f'{self.where}.{p.name}', self.specs[p.name], p.value)
                new[p.name] = p.value
            self.on_change(unflatten(new))
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self.values = new
        self.node.get_logger().info(
            'parameters changed: ' + ', '.join(f'{p.name}={p.value!r}' for p in mine))
        return SetParametersResult(successful=True)


def private_overrides(node, section: Mapping[str, Any]) -> dict[str, Any]:
    """
    Return the ``sim_robot`` section with the node's ROS overrides of its keys applied.

    The overrides (``--params-file``, ``-p``) are applied WITHOUT declaring anything: its
    configuration is the hidden black box and must not show in ``ros2 param``.  The result is
    checked against the schema.
    """
    table = TABLES['sim_robot']
    taken = {name: v for name, v in given_overrides(node).items() if name in table}
    out = unflatten({**flatten(section), **taken}) if taken else dict(section)
    try:
        check_section('sim_robot', out)
    except ValueError as exc:
        raise NodeError(str(exc)) from None
    return out
