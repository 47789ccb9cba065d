"""Servo health: each servo's temperature, input voltage and load, read from
its control table between goals and judged against limits (OK, WARN, ERROR:
diagnostic_msgs/DiagnosticStatus's levels). ROS-free; driver_node publishes
the verdicts on /diagnostics.

Why it matters on Snapbot: an XL-320 shuts itself down at its temperature
limit (65 C by default) and two hours of walking a 1 kg robot on 0.39 N m
servos gets there; a sagging battery weakens every servo in proportion to
its voltage, and the gaits with it (docs/gaits.md, robots that are not the
model: about 30 % weaker and go_straight fails).
"""
from __future__ import annotations

from dataclasses import dataclass

#: diagnostic_msgs/DiagnosticStatus levels.
OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass(frozen=True)
class HealthLimits:
    """When a reading is a warning and when an error (driver.yaml)."""

    temperature_warn: float    # C
    temperature_error: float   # C
    voltage_warn: float        # V: at or below it, a warning
    voltage_error: float       # V
    load_warn: float           # |load| as a fraction of the stall torque


@dataclass(frozen=True)
class ServoHealth:
    """One servo's reading, in SI units (temperature in C, as the servo gives it)."""

    dxl_id: int
    joint: str
    temperature: float = float('nan')   # C
    voltage: float = float('nan')       # V
    load: float = float('nan')          # signed fraction of the stall torque
    error: str = ''                     # why it could not be read ('' = read)

    def judge(self, limits: HealthLimits) -> tuple[int, str]:
        """(level, message): what is wrong, worst first, or the reading itself."""
        if self.error:
            return ERROR, f'not read: {self.error}'
        found: list[tuple[int, str]] = []
        for value, warn, error, what in (
                (self.temperature, limits.temperature_warn, limits.temperature_error, 'hot'),
                (-self.voltage, -limits.voltage_warn, -limits.voltage_error, 'low voltage'),
                (abs(self.load), limits.load_warn, float('inf'), 'high load')):
            if value >= error:
                found.append((ERROR, what))
            elif value >= warn:
                found.append((WARN, what))
        reading = f'{self.temperature:.0f} C, {self.voltage:.1f} V, load {100 * self.load:.0f} %'
        if not found:
            return OK, reading
        level = max(k for k, _ in found)
        return level, f"{', '.join(w for _, w in sorted(found, reverse=True))}: {reading}"
