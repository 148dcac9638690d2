"""Scenario parameters as ROS 2 parameters: declared with descriptors, validated on every set.

Every node declares the whole scenario table (one file, `/**: ros__parameters:`, serves all of
them) and keeps a validated `Scenario`. A set that the scenario's rules refuse is answered with
`SetParametersResult(successful=False, reason=...)` and the node keeps its old values.
"""

import math

from rcl_interfaces.msg import (
    FloatingPointRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.parameter import Parameter

from ..core import scenario as core_scenario
from ..core.errors import ConfigurationError


def _descriptor(spec: core_scenario.ParameterSpec, live: bool) -> ParameterDescriptor:
    description = spec.description
    if spec.choices:
        description += ' One of: ' + ', '.join(spec.choices) + '.'
    if not live:
        description += ' Fixed at start (read-only).'
    d = ParameterDescriptor(description=description, read_only=not live)
    if spec.kind is float:
        # integers are accepted for doubles (10 for 10.0), so typing is checked by the scenario
        d.dynamic_typing = True
        if math.isfinite(spec.low) and math.isfinite(spec.high):
            d.floating_point_range = [FloatingPointRange(from_value=spec.low,
                                                         to_value=spec.high, step=0.0)]
        d.additional_constraints = (f'{"(" if spec.open_low else "["}{spec.low:g}, '
                                    f'{spec.high:g}]')
    else:
        d.type = ParameterType.PARAMETER_STRING
    return d


def declare_scenario(node, live=()) -> core_scenario.Scenario:
    """Declare every scenario parameter on `node`; return the validated scenario.

    The parameters named in `live` are those the node reads again at every use, so a set takes
    effect; every other one is read-only (a `ros2 param set` is refused with the reason).
    Raises ConfigurationError when the values the node was started with are invalid.
    """
    for spec in core_scenario.PARAMETERS:
        node.declare_parameter(spec.name, spec.default, _descriptor(spec, spec.name in live))
    values = {spec.name: node.get_parameter(spec.name).value for spec in core_scenario.PARAMETERS}
    node.scenario = core_scenario.from_parameters(values)
    node.add_pre_set_parameters_callback(_as_doubles)
    node.add_on_set_parameters_callback(lambda params: _on_set(node, params))
    return node.scenario


def _as_doubles(params) -> list:
    """Keep a whole number set for a floating-point parameter a double.

    So `ros2 param set ... 12` leaves the parameter its type.
    """
    return [Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            if p.type_ == Parameter.Type.INTEGER and p.name in core_scenario.SPECS and
            core_scenario.SPECS[p.name].kind is float else p for p in params]


def _on_set(node, params) -> SetParametersResult:
    changes = {p.name: p.value for p in params if p.name in core_scenario.SPECS}
    if not changes:
        return SetParametersResult(successful=True)
    try:
        node.scenario = node.scenario.with_values(**changes)
    except ConfigurationError as exc:
        return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)
