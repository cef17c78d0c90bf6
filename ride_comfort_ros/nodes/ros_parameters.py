# Copyright 2026 ride_comfort_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
ROS parameters from the package's parameter contract (``parameters.py``).

Defaults are the values of the package's ``config/ride_comfort.yaml`` (the one truth);
a ``--params-file`` or launch overrides them. Every parameter gets a descriptor with its
description, unit and range; only the ones listed as dynamic may change at run time.
"""

from __future__ import annotations

import math
import sys
from typing import Any, Iterable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (InvalidParameterTypeException, InvalidParameterValueException,
                              ParameterUninitializedException)
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..config.parameters import ParameterSpec, SEATS, SPECS
from ..errors import ParameterError

LARGEST = 1.0e15
_TYPES = {'float': Parameter.Type.DOUBLE, 'int': Parameter.Type.INTEGER,
          'str': Parameter.Type.STRING, 'bool': Parameter.Type.BOOL,
          'str_list': Parameter.Type.STRING_ARRAY}


def descriptor(spec: ParameterSpec, dynamic: bool) -> ParameterDescriptor:
    """Descriptor with description, unit, rule and range of one parameter."""
    unit = f' [{spec.unit}]' if spec.unit else ''
    if spec.kind == 'rate':     # a number of Hz or the string auto: typed by its value
        return ParameterDescriptor(name=spec.name, dynamic_typing=True,
                                   description=spec.description + unit, read_only=not dynamic,
                                   additional_constraints="finite, > 0, or 'auto'")
    if spec.kind in ('floats', 'sections'):   # a list, or one comma-separated string
        return ParameterDescriptor(
            name=spec.name, dynamic_typing=True, description=spec.description + unit,
            read_only=not dynamic, additional_constraints='a list or a comma-separated string'
            + (' of START_M:END_M:FACTOR' if spec.kind == 'sections' else ' of numbers'))
    d = ParameterDescriptor(name=spec.name, type=_TYPES[spec.kind].value,
                            description=spec.description + unit, read_only=not dynamic)
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    elif spec.kind == 'float' and spec.rule in ('positive', 'non_negative', 'ratio'):
        low, top = spec.bounds or (0.0, 1.0 if spec.rule == 'ratio' else LARGEST)
        if spec.rule == 'positive' and low <= 0.0:
            # a range is inclusive: from 0 it promised 0 (stale_timeout 0.0 was then
            # refused); the smallest positive double is what "> 0" allows
            low = sys.float_info.min
        d.floating_point_range = [FloatingPointRange(from_value=low, to_value=top, step=0.0)]
        d.additional_constraints = {'positive': 'finite, > 0', 'non_negative': 'finite, >= 0',
                                    'ratio': '0 <= value < 1'}[spec.rule]
        if spec.bounds:
            d.additional_constraints += f', within {spec.range_text()} ({spec.why})'
    elif spec.kind == 'int' and spec.rule in ('positive', 'non_negative'):
        d.integer_range = [IntegerRange(from_value=1 if spec.rule == 'positive' else 0,
                                        to_value=2 ** 31 - 1, step=1)]
    return d


# set by rclpy or by a subscription's QoSOverridingOptions after the node's own declarations
ROS_PREFIXES = ('qos_overrides.',)


def _given(node: Node) -> dict[str, Parameter]:
    # The values given to this node (-p, --params-file, launch parameters), by name. rclpy
    # keeps them in Node._parameter_overrides and has no public reader; declare_parameter
    # applies them (the only two uses of the private name are here).
    return node._parameter_overrides


def _doubles(parameters: Iterable[Parameter]) -> list[Parameter]:
    """Integers given for float parameters, as doubles (``speed_kmh:=200`` is 200.0)."""
    out = []
    for p in parameters:
        spec = SPECS.get(p.name)
        if spec is not None and spec.kind == 'float' and p.type_ == Parameter.Type.INTEGER:
            p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
        out.append(p)
    return out


def unknown_names(node: Node, names: Iterable[str]) -> list[str]:
    """
    Names given to ``node`` that neither of the package's nodes has: typos (``imu_topic``).

    A parameter of the other node is not unknown: a ``/**`` section of a shared file may
    hand it to both; rclpy's own and ``qos_overrides.*`` are not either.
    """
    known = set(names)
    return sorted(n for n in _given(node) if n not in known and n not in SPECS
                  and not node.has_parameter(n) and not n.startswith(ROS_PREFIXES))


def declare(node: Node, defaults: dict[str, Any], names: Iterable[str],
            dynamic: Iterable[str] = ()) -> None:
    """
    Declare ``names`` with the package defaults; absent defaults stay unset (typed).

    Refuses (ParameterError) a given name no node of the package has. An integer given for
    a float parameter is taken as that number (rclpy's typed descriptor would refuse it),
    at start-up and in ``ros2 param set``.
    """
    names = list(names)
    typo = unknown_names(node, names)
    if typo:
        raise ParameterError(f'node {node.get_fully_qualified_name()}: unknown parameter '
                             f"'{typo[0]}' (this node's parameters: "
                             f"{', '.join(sorted(names))})")
    given = _given(node)
    for p in _doubles(given.values()):
        given[p.name] = p
    node.add_pre_set_parameters_callback(_doubles)
    dynamic = set(dynamic)
    for name in names:
        spec = SPECS[name]
        value = defaults.get(name)
        if spec.kind == 'rate':
            value = 'auto' if value is None else value
        if spec.kind in ('floats', 'sections'):   # '' types it: an empty list would not
            value = spec.text(value or [])
        try:
            node.declare_parameter(name, _TYPES[spec.kind] if value is None else value,
                                   descriptor(spec, name in dynamic))
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            # a given value outside the descriptor's range or of the wrong type
            reason = str(exc).splitlines()[0]
            raise ParameterError(f'node {node.get_fully_qualified_name()}: parameter '
                                 f"'{name}': {reason}") from None


def declare_seats(node: Node, defaults: dict[str, str]) -> dict[str, Any]:
    """
    Declare the estimator's ``seats.NAME.ROLE`` parameters; return their values by name.

    ROS flattens a params file's ``seats:`` mapping into these names, so which ones exist
    is known only from what the node is given (its overrides) and the package ``defaults``
    (``parameters.seat_parameters``). Declared before ``declare``, they are not refused as
    unknown there; their values are checked by ``parameters.check_seats`` (one line).
    """
    given = [n for n in _given(node) if n.startswith(SEATS + '.')]
    names = sorted(set(given) | set(defaults))
    for name in names:
        d = ParameterDescriptor(name=name, type=Parameter.Type.STRING.value, read_only=True,
                                description="a seat's sensor_msgs/Imu topic (EN 12299 N_VA): "
                                            'floor, seat (pan) or backrest')
        try:
            node.declare_parameter(name, defaults.get(name, Parameter.Type.STRING), d)
        except (InvalidParameterValueException, InvalidParameterTypeException) as exc:
            reason = str(exc).splitlines()[0]
            raise ParameterError(f'node {node.get_fully_qualified_name()}: parameter '
                                 f"'{name}': {reason}") from None
    return values(node, names)


def values(node: Node, names: Iterable[str]) -> dict[str, Any]:
    """Return the current values of ``names``; unset ones are left out."""
    out = {}
    for name in names:
        try:
            value = node.get_parameter(name).value
        except ParameterUninitializedException:   # declared by type only, never given
            continue
        out[name] = list(value) if isinstance(value, (list, tuple)) else value
    return out


def is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and \
        math.isfinite(value)
