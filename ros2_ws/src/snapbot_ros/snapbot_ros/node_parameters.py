"""A node's settings as ROS parameters: declared from its NodeSettings class,
checked at start-up and at every change, in effect as soon as accepted.

A value the settings refuse stops the node at start-up (ValueError: exit code
2 through run_node) and is refused at run time with the reason, so
`ros2 param set` answers "Setting parameter failed: <reason>" and the node
keeps the old value. Fields in READ_ONLY are declared read-only: they shaped
what the node built at start-up (topics, clients, timers, a model), so a
change could not take effect.
"""
from __future__ import annotations

import threading
from collections.abc import Callable
from typing import Generic, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterValueException
from rclpy.node import Node

from snapbot_ros.settings import NodeSettings

S = TypeVar('S', bound=NodeSettings)


class ParameterSettings(Generic[S]):
    """The node's current settings, `.value` (or `settings['name']`), kept equal
    to its parameters.

    Code that reads a value where it uses it sees a change at once. For what
    the node built from its settings, on_change(old, new) runs after an
    accepted change and rebuilds it; it must not fail: what the node could
    not apply while running, check_change(old, new) refuses (ValueError).
    """

    def __init__(self, node: Node, cls: type[S], on_change: Callable[[S, S], None] | None = None,
                 check_change: Callable[[S, S], None] | None = None):
        self._on_change, self._check_change = on_change, check_change
        self._lock = threading.Lock()
        defaults = cls.defaults()
        self._names = frozenset(defaults)
        descriptions = cls.descriptions()
        for name, value in defaults.items():
            # dynamic_typing: 2 for a float (YAML, -p) is fine; the settings class checks types.
            descriptor = ParameterDescriptor(description=descriptions.get(name, ''), dynamic_typing=True,
                                             read_only=name in cls.READ_ONLY)
            if name in cls.RANGES:
                lo, hi = cls.RANGES[name]
                if isinstance(value, float):
                    descriptor.floating_point_range = [FloatingPointRange(from_value=float(lo), to_value=float(hi))]
                else:
                    descriptor.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            try:
                node.declare_parameter(name, value, descriptor)
            except InvalidParameterValueException:
                # An override outside the range: declared without it, so that the
                # settings refuse it with their reason (and exit code 2).
                descriptor.floating_point_range, descriptor.integer_range = [], []
                node.declare_parameter(name, value, descriptor)
                cls.check_range(name, node.get_parameter(name).value)
                raise
        self.value: S = cls.from_values({n: node.get_parameter(n).value for n in defaults})
        self._accepted: S | None = None
        node.add_on_set_parameters_callback(self._check)
        node.add_post_set_parameters_callback(self._apply)

    def __getitem__(self, name: str):
        return getattr(self.value, name)

    def _changes(self, params) -> dict:
        return {p.name: p.value for p in params if p.name in self._names}

    def _check(self, params) -> SetParametersResult:
        changes = self._changes(params)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            accepted = self.value.replace(**changes)
            if self._check_change is not None:
                self._check_change(self.value, accepted)
        except ValueError as e:
            return SetParametersResult(successful=False, reason=str(e))
        with self._lock:
            self._accepted = accepted
        return SetParametersResult(successful=True)

    def _apply(self, params) -> None:
        if not self._changes(params):
            return
        with self._lock:
            old, new, self._accepted = self.value, self._accepted, None
            if new is None:
                return
            self.value = new
        if self._on_change is not None:
            self._on_change(old, new)
