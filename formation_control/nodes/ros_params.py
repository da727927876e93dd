"""Declare a parameter dataclass on an rclpy node (description + range) and read it back."""

from __future__ import annotations

from typing import TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from sim_world.params import from_mapping, param_specs

P = TypeVar("P")


def _descriptor(default, s) -> ParameterDescriptor:
    d = ParameterDescriptor(description=s.description)
    if isinstance(default, tuple):
        d.type = ParameterType.PARAMETER_DOUBLE_ARRAY
    elif isinstance(default, bool):
        d.type = ParameterType.PARAMETER_BOOL
    elif isinstance(default, int):
        d.type = ParameterType.PARAMETER_INTEGER
        if s.min is not None and s.max is not None:
            d.integer_range = [IntegerRange(from_value=int(s.min), to_value=int(s.max), step=1)]
    elif isinstance(default, float):
        d.type = ParameterType.PARAMETER_DOUBLE
        if s.min is not None and s.max is not None:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(s.min), to_value=float(s.max), step=0.0)
            ]
    else:
        d.type = ParameterType.PARAMETER_STRING
    return d


def declare(node, cls: type[P]) -> P:
    """Declare every field of ``cls`` on ``node`` and return the dataclass of the values.

    Raises ValueError (one line) for a value outside its range or otherwise invalid.
    """
    values = {}
    for name, (default, s) in param_specs(cls).items():
        # an empty list has no type of its own: declare it typed and uninitialised
        value = (
            (list(default) or Parameter.Type.DOUBLE_ARRAY)
            if isinstance(default, tuple)
            else default
        )
        param = node.declare_parameter(name, value, _descriptor(default, s))
        values[name] = default if param.value is None else param.value
    return from_mapping(cls, values, source=f"node '{node.get_name()}'")
