"""The open-loop trajectory player on a servo bus (a TrajectoryPlayer).

One worker thread owns the bus and does all I/O: idle position reads at the
state rate, plans, torque and shutdown. Callers (the action server, the
node's services) hand it jobs and wait. Safety rules, whatever a caller says:

- nothing is written before the first complete good read (state unknown);
- torque on first sets every goal to the present position;
- a plan is checked against the calibrated range and tick range as a whole
  before its first write; a start far from the present pose is approached at
  a bounded speed, not jumped to;
- on cancel or a fault mid-plan every servo is told to hold where it was
  last read (the silent one included, in case it still listens);
- consecutive failed reads beyond a bound, or a hardware error, put the
  driver in FAULT: goals are refused and torque is turned off if configured;
  a torque-on request that succeeds clears it;
- on shutdown torque goes off when configured, else the servos hold.
"""
from __future__ import annotations

import enum
import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from snapbot_description.joints import JointTable
from snapbot_description.motion import smooth_move
from snapbot_description.trajectory import (
    ExecutionResult,
    Plan,
    Progress,
    TrajectoryError,
    make_plan,
)
from snapbot_driver.bus import BusError, ReadResult
from snapbot_driver.health import HealthLimits, ServoHealth
from snapbot_driver.servo_models import Calibration
from snapbot_ros.settings import NodeSettings, require

log = logging.getLogger('snapbot_driver')


class State(enum.Enum):
    UNKNOWN = 'unknown'  # no complete good read yet
    READY = 'ready'
    FAULT = 'fault'


@dataclass(frozen=True)
class DriverSettings(NodeSettings):
    """driver_node's settings, the player's among them, as config/driver.yaml
    (what each means: that file's comments). No defaults here: the YAML holds
    them (DriverSettings.from_values())."""

    CONFIG = ('snapbot_driver', 'driver.yaml')
    # The bus, the calibration and the state loop's rate are set up at start-up.
    READ_ONLY = frozenset({'port', 'baudrate', 'servo_model', 'ids', 'calibration_file', 'latency_timer_ms',
                           'state_rate', 'torque_on_start', 'health_rate'})
    RANGES = {'baudrate': (9600, 10_500_000), 'latency_timer_ms': (0.1, 1000.0), 'state_rate': (20.0, 1000.0),
              'max_read_failures': (1, 100_000), 'approach_speed': (0.01, 20.0), 'home_speed': (0.01, 20.0),
              'max_lateness': (0.01, 10.0), 'health_rate': (0.0, 10.0), 'temperature_warn': (0.0, 150.0),
              'temperature_error': (0.0, 150.0), 'voltage_warn': (0.0, 30.0), 'voltage_error': (0.0, 30.0),
              'load_warn': (0.0, 2.0)}
    #: rad: closer than this to a plan's first point, no approach.
    approach_tolerance: ClassVar[float] = 0.02
    #: s, spacing of generated (approach, home) commands.
    command_period: ClassVar[float] = 0.05

    port: str                      # the serial device (U2D2, USB2Dynamixel)
    baudrate: int
    servo_model: str               # a key of config/servo_models.yaml
    ids: tuple[int, ...]           # () = the calibration file's; else one per joint, joint-table order
    calibration_file: str          # '' = this package's config/calibration.yaml
    latency_timer_ms: float        # the USB adapter's; the SDK's packet timeout is 2x this + 2 ms
    state_rate: float              # Hz, idle bus reads and /joint_states
    torque_on_start: bool          # after the first good read, goals = present positions
    torque_off_on_shutdown: bool
    torque_off_on_fault: bool
    max_read_failures: int         # consecutive failed reads before FAULT
    approach_speed: float          # rad/s, move to a trajectory's first point
    home_speed: float              # rad/s, ~/go_home
    max_lateness: float            # s a command may fall behind its time before the plan stops (a stall)
    health_rate: float             # Hz of temperature, voltage and load reads between goals (0: none)
    temperature_warn: float        # C
    temperature_error: float       # C
    voltage_warn: float            # V, at or below
    voltage_error: float           # V, at or below
    load_warn: float               # |load|, a fraction of the stall torque

    def check(self) -> None:
        from snapbot_driver.servo_models import get_model
        get_model(self.servo_model)  # ConfigError (a ValueError) names the known models
        require(bool(self.port), 'port must name the serial device')
        require(self.temperature_warn <= self.temperature_error,
                f'temperature_warn {self.temperature_warn} must not exceed temperature_error {self.temperature_error}')
        require(self.voltage_warn >= self.voltage_error,
                f'voltage_warn {self.voltage_warn} must not be below voltage_error {self.voltage_error}')

    @property
    def health_limits(self) -> HealthLimits:
        return HealthLimits(self.temperature_warn, self.temperature_error, self.voltage_warn,
                            self.voltage_error, self.load_warn)


class ServoPlayer:
    """Implements snapbot_description's TrajectoryPlayer on a ServoBus."""

    def __init__(self, bus, calibration: Calibration, table: JointTable,
                 config: DriverSettings | None = None):
        if tuple(calibration.joint_names) != tuple(table.names):
            raise ValueError('calibration and joint table disagree on the joints')
        # Replaced whole by the node when a setting changes; read where used.
        self.bus, self.cal, self.table = bus, calibration, table
        self.cfg = config or DriverSettings.from_values()
        n = len(table)
        self._lock = threading.Lock()        # guards the cached state below
        self._q = np.full(n, np.nan)
        self._dq = np.zeros(n)
        self._t_read = None
        self._ticks: dict[int, int] = {}     # last good reading per id (raw)
        self._health: list[ServoHealth] = []  # the last health read, joint-table order
        self._state = State.UNKNOWN
        self._message = 'starting'
        self._torque = False
        self._failures = 0
        self._start_torque = False           # torque on still owed from start-up
        self._jobs: queue.Queue = queue.Queue()
        self._busy = threading.Lock()        # one motion at a time
        self._cancel = threading.Event()
        self._cancel_why = 'canceled'        # what stopped the plan: the client, torque off, shutdown
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- public API (any thread) ------------------------------------------------------
    def start(self) -> 'ServoPlayer':
        self._thread = threading.Thread(target=self._worker, name='servo-bus', daemon=True)
        self._thread.start()
        return self

    def shutdown(self, timeout: float = 5.0) -> None:
        if self._thread and self._thread.is_alive():
            self._interrupt('stopped: the driver is shutting down')
            self._submit(self._do_shutdown, wait=False)
            self._thread.join(timeout)

    def status(self) -> tuple[State, str, bool]:
        with self._lock:
            return self._state, self._message, self._torque

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        with self._lock:
            return self._q.copy(), self._dq.copy()

    def execute(self, plan: Plan, feedback: Callable[[Progress], None],
                should_cancel: Callable[[], bool]) -> ExecutionResult:
        return self._execute(plan, feedback, should_cancel)

    def _execute(self, plan, feedback, should_cancel, start=None) -> ExecutionResult:
        """`start`: a pose outside the calibrated range that the plan leaves from."""
        if not self._busy.acquire(blocking=False):
            return self._fail('refused: another motion is running')
        try:
            why = self._refusal(plan, start)
            if why:
                return self._fail(f'refused: {why}')
            progress: queue.Queue = queue.Queue()
            self._cancel.clear()
            fut = self._submit(lambda: self._run_plan(plan, progress.put, start), wait=False)
            while True:
                try:
                    result = fut.result(timeout=0.02)
                    break
                except TimeoutError:
                    if not self._thread.is_alive():
                        return self._fail('the servo bus thread has stopped')
                if should_cancel() and not self._cancel.is_set():
                    self._interrupt('canceled')
                while not progress.empty():
                    feedback(progress.get())
            while not progress.empty():
                feedback(progress.get())
            return result
        finally:
            self._busy.release()

    def set_torque(self, on: bool) -> tuple[bool, str]:
        """Torque off also stops a running plan first (an operator's stop)."""
        if on and not self._busy.acquire(blocking=False):
            return False, 'a motion is running'
        try:
            if not on:
                self._interrupt('stopped: torque off requested')
            return self._submit(lambda: self._do_torque(on))
        except RuntimeError as e:
            return False, str(e)
        finally:
            if on:
                self._busy.release()

    def _interrupt(self, why: str) -> None:
        self._cancel_why = why
        self._cancel.set()

    def go_home(self) -> tuple[bool, str]:
        """Move slowly (home_speed) from where the joints are to the home pose."""
        q, _ = self.joint_state()
        if not np.all(np.isfinite(q)):
            return False, 'joint state unknown'
        q0 = q  # may be outside the calibrated range (moved by hand): the way home leads back in
        # The one planner of moves to a pose: eased, no joint faster than home_speed.
        t, pos = smooth_move(q0, self.table.home, self.cfg.home_speed, 1.0 / self.cfg.command_period)
        try:
            plan = make_plan(self.table.names, t, pos, 1, self.table)
        except TrajectoryError as e:
            return False, f'cannot plan the way home: {e}'
        r = self._execute(plan, lambda _p: None, lambda: False, start=q0)
        return r.success, r.message or f'home in {r.duration:.2f} s'

    # -- checks ----------------------------------------------------------------------
    def _refusal(self, plan: Plan, start=None) -> str:
        state, message, torque = self.status()
        if state is State.UNKNOWN:
            return f'servo state unknown ({message})'
        if state is State.FAULT:
            return f'driver in fault: {message}'
        if not torque:
            return 'torque is off (call set_torque first)'
        if tuple(plan.joint_names) != tuple(self.table.names):
            return 'plan joints differ from the joint table'
        if start is None:
            return self.cal.check_positions(plan.positions)
        return self.cal.check_positions(plan.positions, np.minimum(self.cal.lower, start),
                                        np.maximum(self.cal.upper, start))

    def _fail(self, message: str, canceled: bool = False, errors=None, duration=0.0, points=0):
        e = np.zeros(len(self.table)) if errors is None else errors
        return ExecutionResult(False, message, float(e.max(initial=0.0)), e, duration, points, canceled)

    # -- worker ----------------------------------------------------------------------
    def _submit(self, fn, wait: bool = True):
        fut: Future = Future()
        self._jobs.put((fn, fut))
        if not wait:
            return fut
        while True:
            try:
                return fut.result(timeout=0.1)
            except TimeoutError:
                if not (self._thread and self._thread.is_alive()):
                    raise RuntimeError('the servo bus thread has stopped') from None

    def _worker(self) -> None:
        # Until the bus opens (every servo answers PING with the right model)
        # jobs are refused and the open is retried once a second.
        self._try_open()
        period = 1.0 / self.cfg.state_rate
        next_read = next_health = time.monotonic()
        while not self._stop.is_set():
            try:
                fn, fut = self._jobs.get(timeout=max(0.0, next_read - time.monotonic()))
            except queue.Empty:
                fn = None
            if fn is not None:
                try:
                    fut.set_result(fn())
                except Exception as e:  # a job's failure must not kill the bus thread
                    log.exception('bus job failed')
                    fut.set_exception(e)
                continue
            next_read = max(next_read + period, time.monotonic())
            if not self.bus.is_open:
                self._try_open()
                next_read = time.monotonic() + 1.0
                continue
            try:
                self._idle_read()
                # Between goals only (a plan is a job): never in the way of its writes.
                if self.cfg.health_rate > 0 and time.monotonic() >= next_health:
                    next_health = time.monotonic() + 1.0 / self.cfg.health_rate
                    self._read_health()
            except Exception:  # keep the bus thread alive; a real fault shows up as failed reads
                log.exception('idle read failed')

    def _try_open(self) -> None:
        try:
            self.bus.open()
            self._set_state(State.UNKNOWN, 'bus open, waiting for a good read')
        except BusError as e:
            if self.status()[1] != f'bus not ready: {e}':
                log.error('bus not ready: %s', e)
            self._set_state(State.UNKNOWN, f'bus not ready: {e}')
            self.bus.close()

    def _idle_read(self) -> None:
        res = self._read()
        state, _, _ = self.status()
        if state is State.UNKNOWN and res.ok:
            self._set_state(State.READY, 'ready')
            self._start_torque = self.cfg.torque_on_start
        if self._start_torque and state is not State.FAULT and res.ok:
            ok, msg = self._do_torque(True)
            self._start_torque = not ok  # a transient failure: try again at the next read
            if not ok:
                log.error('torque on at start-up failed: %s', msg)

    def _read_health(self) -> None:
        read = self.bus.read_health()
        if not read:
            return
        health = []
        for dxl_id, joint in zip(self.cal.ids, self.table.names):
            r = read.get(dxl_id, 'not read')
            health.append(ServoHealth(dxl_id, joint, error=r) if isinstance(r, str)
                          else ServoHealth(dxl_id, joint, *r))
        with self._lock:
            self._health = health

    def health(self) -> list[ServoHealth]:
        """The last health read, joint-table order (empty: none yet)."""
        with self._lock:
            return list(self._health)

    def _read(self) -> ReadResult:
        """Read all positions, update the cache, count failures, trip FAULT."""
        res = self.bus.read_positions()
        now = time.monotonic()
        with self._lock:
            if res.ticks:
                self._ticks.update(res.ticks)
                fresh = self.cal.to_rad(np.array([res.ticks.get(i, np.nan) for i in self.cal.ids]))
                q = np.where(np.isnan(fresh), self._q, fresh)
                if self._t_read is not None and now > self._t_read and np.all(np.isfinite(self._q)):
                    self._dq = np.nan_to_num((q - self._q) / (now - self._t_read))
                self._q, self._t_read = q, now
            self._failures = 0 if res.ok else self._failures + 1
            failures = self._failures
        if not res.ok:
            hw = {i: r for i, r in res.faults.items() if 'hardware error' in r}
            if hw or failures >= self.cfg.max_read_failures:
                self._enter_fault(_describe(hw or res.faults))
        return res

    def _enter_fault(self, why: str) -> None:
        state, _, _ = self.status()
        if state is State.FAULT:
            return
        log.error('fault: %s', why)
        with self._lock:
            self._state, self._message = State.FAULT, why
            if self.cfg.torque_off_on_fault:
                self._torque = False
        if self.cfg.torque_off_on_fault:
            faults = self._torque_off()
            if faults:
                log.error('torque off failed: %s', _describe(faults))

    def _set_state(self, state: State, message: str) -> None:
        with self._lock:
            self._state, self._message = state, message

    def _hold(self) -> None:
        """Every servo: goal = where it was last read (stop, do not go limp)."""
        with self._lock:
            ticks = dict(self._ticks)
        if set(ticks) != set(self.cal.ids):
            return  # never read a servo: no safe goal for it, write nothing
        try:
            self.bus.write_goals(ticks)
        except BusError as e:
            log.error('hold failed: %s', e)

    def _do_torque(self, on: bool) -> tuple[bool, str]:
        self._start_torque = False  # an explicit request overrides the start-up one
        if not self.bus.is_open:
            return False, 'bus not open'
        if on:
            res = self._read()
            if not res.ok:
                return False, f'cannot read every servo: {_describe(res.faults)}'
            self.bus.write_goals(res.ticks)  # torque on must not move anything
        faults = self.bus.set_torque(on)
        with self._lock:
            self._torque = on and not faults
        if faults:
            if on:
                self.bus.set_torque(False)
            return False, f'torque {"on" if on else "off"} failed: {_describe(faults)}'
        if on:
            self._set_state(State.READY, 'ready')
        return True, f'torque {"on" if on else "off"}'

    def _torque_off(self) -> dict[int, str]:
        """Torque off everywhere, once more for servos whose answer was lost."""
        faults = self.bus.set_torque(False)
        return self.bus.set_torque(False, sorted(faults)) if faults else {}

    def _do_shutdown(self) -> None:
        try:
            if self.bus.is_open:
                if self.cfg.torque_off_on_shutdown:
                    faults = self._torque_off()
                    if faults:
                        log.error('torque off at shutdown failed: %s', _describe(faults))
                else:
                    self._hold()
        finally:
            self.bus.close()
            self._stop.set()

    # -- the plan ----------------------------------------------------------------------
    def _run_plan(self, plan: Plan, report: Callable[[Progress], None], start=None) -> ExecutionResult:
        why = self._refusal(plan, start)  # state may have changed while the job queued
        if why:
            return self._fail(f'refused: {why}')
        res = self._read()
        if not res.ok:
            self._hold()
            return self._fail(f'cannot start: {_describe(res.faults)}')
        q_now, _ = self.joint_state()
        times, positions, first = self._with_approach(plan, q_now)
        n_plan, n_cmd = len(plan), len(times)
        err = np.zeros(len(self.table))
        last_goal, last_is_plan = q_now, False
        t0 = time.monotonic()
        state_period = 1.0 / self.cfg.state_rate
        k = -1
        while k + 1 < n_cmd:
            k += 1
            target = t0 + times[k]
            while True:  # sleep until the command's time; never spin
                if self._cancel.is_set():
                    self._hold()
                    why = self._cancel_why
                    return self._fail(why, why == 'canceled', err, time.monotonic() - t0, max(0, k - first))
                left = target - time.monotonic()
                if left <= 0:
                    break
                if left > 1.5 * state_period:
                    time.sleep(state_period)
                    self._read()  # keep /joint_states fresh through slow plans
                else:
                    time.sleep(left)
            # Behind the plan (a slow read, a loaded host): the latest command
            # whose time has come, never the missed ones in a burst. Far behind
            # (the process stopped, the machine suspended): stop; what is
            # played now would not be the plan.
            late = time.monotonic() - target
            if late > self.cfg.max_lateness:
                self._hold()
                return self._fail(f'fell {late:.2f} s behind the plan at command {k - first} (max_lateness '
                                  f'{self.cfg.max_lateness:g} s): the driver or its host stalled', False, err,
                                  time.monotonic() - t0, max(0, k - first))
            while k + 1 < n_cmd and t0 + times[k + 1] <= time.monotonic():
                k += 1
            # Write first, at the deadline: a read's round trip (up to the USB
            # latency timer) must not delay the command. The read right after
            # it still sees where the previous goal got the servos.
            try:
                self.bus.write_goals(dict(zip(self.cal.ids, self.cal.to_ticks(positions[k]).tolist())))
            except BusError as e:
                self._hold()
                return self._fail(f'write failed at command {k - first}: {e}', False, err,
                                  time.monotonic() - t0, max(0, k - first))
            res = self._read()
            if not res.ok and not any('hardware error' in r for r in res.faults.values()):
                # One retry: a lone lost or garbled reply (noise on the bus, a
                # late reply on a loaded host) is not a silent servo.
                res = self._read()
            if not res.ok:
                self._hold()
                return self._fail(f'servo fault at command {k - first} '
                                  f'(t = {times[k] - times[first]:.3f} s): {_describe(res.faults)}',
                                  False, err, time.monotonic() - t0, max(0, k + 1 - first))
            q_meas, _ = self.joint_state()
            if last_is_plan:
                err = np.maximum(err, np.abs(last_goal - q_meas))
            last_goal, last_is_plan = positions[k], k >= first
            if k >= first:
                i = k - first
                report(Progress((i + 1) / n_plan, int(plan.repeat_index[i]),
                                time.monotonic() - t0, float(err.max())))
        # The last command's error: one period later, where did the servos get?
        time.sleep(self.cfg.command_period)
        res = self._read()
        if not res.ok:
            self._hold()
            return self._fail(f'servo fault after the last command: {_describe(res.faults)}',
                              False, err, time.monotonic() - t0, n_plan)
        q_meas, _ = self.joint_state()
        err = np.maximum(err, np.abs(last_goal - q_meas))
        return ExecutionResult(True, '', float(err.max()), err, time.monotonic() - t0, n_plan)

    def _with_approach(self, plan: Plan, q_now: np.ndarray):
        """Prefix a bounded-speed move from the present pose to the first point;
        the plan's own times then start after it. Returns (times, positions, index
        of the plan's first command)."""
        q0 = plan.positions[0]
        dist = float(np.max(np.abs(q0 - q_now)))
        if dist <= self.cfg.approach_tolerance:
            return plan.times, plan.positions, 0
        # The one planner of moves to a pose, no joint faster than approach_speed;
        # its last point is the plan's first, due at dur + t_0.
        t, q = smooth_move(q_now, q0, self.cfg.approach_speed, 1.0 / self.cfg.command_period)
        ta, qa, dur = t[:-1], q[:-1], float(t[-1])  # between here and a checked point
        return (np.concatenate([ta, dur + plan.times]), np.concatenate([qa, plan.positions]), len(ta))


def _describe(faults: dict[int, str]) -> str:
    return '; '.join(f'servo {i}: {r}' for i, r in sorted(faults.items()))


def player_from_params(params: dict | DriverSettings, table: JointTable) -> ServoPlayer:
    """Validate the whole configuration (model, calibration, ids) and build an
    unstarted player; raises ConfigError before any bus I/O."""
    from snapbot_driver.bus import ServoBus
    from snapbot_driver.servo_models import ConfigError, get_model, load_calibration

    try:
        cfg = params if isinstance(params, DriverSettings) else DriverSettings.from_values(params)
    except ValueError as e:
        raise ConfigError(str(e)) from None
    model = get_model(cfg.servo_model)
    cal = load_calibration(table, model, cfg.calibration_file or None, list(cfg.ids) or None)
    bus = ServoBus(cfg.port, cfg.baudrate, model, list(cal.ids), cfg.latency_timer_ms)
    return ServoPlayer(bus, cal, table, cfg)
