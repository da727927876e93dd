"""Declare a parameter dataclass on an rclpy node (description + range) and read it back;
parameters as Nav2 treats them: a misspelt override stops the node, a parameter that cannot
change while it runs is read-only, the others take effect when set."""

from __future__ import annotations

import dataclasses
import difflib
from typing import Callable, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.parameter import Parameter

from sim_world.params import WorldParams, field_names, from_mapping, param_specs

# every node may be handed params/world.yaml (keyed /**) whole; rclpy's own parameters
SHARED = field_names(WorldParams) | {"use_sim_time", "start_type_description_service"}

P = TypeVar("P")


def _descriptor(default, s) -> ParameterDescriptor:
    d = ParameterDescriptor(description=s.description, read_only=not s.dynamic)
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


def refuse_unknown_overrides(node) -> None:
    """ValueError naming every parameter given to ``node`` that it does not declare (and that
    is not a world parameter or rclpy's), with the nearest declared name: rclpy alone ignores
    them, so a typo (``data_timout_s``) would silently leave the default in force."""
    overrides = node._parameter_overrides  # rclpy's own record of what it was given
    unknown = sorted(
        name
        for name in overrides
        if not node.has_parameter(name)
        and name not in SHARED
        and not name.startswith("qos_overrides.")
    )
    if unknown:
        declared = list(node._parameters)
        hints = []
        for name in unknown:
            near = difflib.get_close_matches(name, declared, n=1)
            hints.append(f"{name} (did you mean {near[0]}?)" if near else name)
        raise ValueError(f"unknown parameter(s): {', '.join(hints)}")


def on_change(node, get: Callable[[], P], put: Callable[[P], None]) -> None:
    """Take new values of the dataclass's dynamic parameters while ``node`` runs: rclpy has
    checked type, range and read-only already; the dataclass's own checks run here, and
    ``put`` receives the new dataclass. A refused value keeps the old one, with the reason."""
    names = {f.name for f in dataclasses.fields(get())}

    def callback(params: list[Parameter]) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in names}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            put(dataclasses.replace(get(), **changes))
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
