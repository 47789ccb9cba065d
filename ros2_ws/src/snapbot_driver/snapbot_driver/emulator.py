"""A Protocol 2.0 servo bus on a pseudo-terminal, for tests and benchmarks.

The driver opens the pty's slave path with the unmodified dynamixel_sdk as if
it were a U2D2; this side answers PING, READ, WRITE, SYNC_READ and
SYNC_WRITE from the servo model's control table. What moves the servos
behind the table is pluggable (`ServoMotion`): by default they move toward
their goal at a limited speed while torque is on, so tracking error is real;
snapbot_sim's servo bus puts the simulated robot's joints there instead.
Faults are switchable at run time: a silent servo, a hardware error (alert
bit, Hardware Error Status, torque off, as X-series firmware does) and
garbled replies (bad CRC). Every goal write and every position read answered
is logged with a CLOCK_MONOTONIC timestamp, comparable across processes.

Standalone:  python -m snapbot_driver.emulator --model xl320 --ids 1-8
(prints the port; commands on stdin: silent ID, error ID BITS, garble ID, clear).
"""
from __future__ import annotations

import argparse
import math
import os
import select
import sys
import threading
import time
import tty
from dataclasses import dataclass, field

from snapbot_driver import protocol as p
from snapbot_driver.servo_models import ServoModel, get_model

_READ_ONLY = ('model_number', 'present_position', 'present_speed', 'present_velocity',
              'moving', 'moving_status', 'hardware_error_status', 'present_load', 'present_voltage',
              'present_temperature')


@dataclass
class EmulatedServo:
    """One servo's control table and the state behind it (ticks)."""

    dxl_id: int
    model: ServoModel
    present: float           # ticks, set by the ServoMotion
    goal: int = 0
    torque: bool = False
    hw_error: int = 0
    silent: bool = False
    garbled: bool = False
    temperature: float = 25.0  # C, of the windings (Heat)
    voltage: float = 7.4       # V at its input (Battery)
    load: float = 0.0          # fraction of the stall torque, from the ServoMotion
    table: bytearray = field(default_factory=lambda: bytearray(1024))

    def __post_init__(self):
        self.goal = int(round(self.present))
        self._put('model_number', self.model.model_number)
        self._put('id', self.dxl_id)
        self._sync_table()

    @property
    def driving(self) -> bool:
        """Torque on and no hardware error: the motor holds its goal."""
        return self.torque and not self.hw_error

    def _put(self, name: str, value: int) -> None:
        if self.model.has(name):
            r = self.model.reg(name)
            self.table[r.address:r.address + r.size] = int(value).to_bytes(r.size, 'little', signed=value < 0)

    def _sync_table(self) -> None:
        self._put('present_position', int(round(self.present)))
        self._put('goal_position', self.goal)
        self._put('torque_enable', int(self.torque))
        self._put('hardware_error_status', self.hw_error)
        self._put('present_temperature', int(round(self.temperature)))
        self._put('present_voltage', int(round(self.voltage / self.model.VOLT_PER_TICK)))
        self._put('present_load', self.model.encode_load(self.load))
        moving = int(self.torque and abs(self.goal - self.present) > 0.5 and not self.hw_error)
        self._put('moving', moving)

    @property
    def error_byte(self) -> int:
        return p.ALERT if self.hw_error else 0

    def read(self, addr: int, n: int) -> tuple[int, bytes]:
        if addr + n > len(self.table):
            return p.ERR_ACCESS | self.error_byte, b''
        return self.error_byte, bytes(self.table[addr:addr + n])

    def write(self, addr: int, data: bytes) -> int:
        """Apply a write; return the status error byte."""
        hits = {name: r for name, r in self.model.registers.items()
                if r.address < addr + len(data) and addr < r.address + r.size}
        if any(name in _READ_ONLY for name in hits):
            return p.ERR_ACCESS | self.error_byte
        g = self.model.reg('goal_position')
        if addr == g.address and len(data) >= g.size:
            value = int.from_bytes(data[:g.size], 'little', signed=True)
            if not 0 <= value <= self.model.max_tick:
                return p.ERR_DATA_RANGE | self.error_byte
        self.table[addr:addr + len(data)] = data
        for name, r in hits.items():
            value = int.from_bytes(self.table[r.address:r.address + r.size], 'little')
            if name == 'goal_position':
                self.goal = value
            elif name == 'torque_enable':
                self.torque = bool(value) and not self.hw_error
        self._sync_table()
        return self.error_byte


@dataclass
class Heat:
    """Winding temperature, first order: towards ambient + rise x load^2 with
    time constant tau. With these defaults a servo held at its stall torque
    passes the XL-320's 65 C limit in about 3.5 minutes; one that walks at a
    third of it settles near 34 C; at rest it cools by 1/e in 5 minutes."""

    ambient: float = 25.0   # C
    rise: float = 80.0      # C above ambient, at the stall torque held
    tau: float = 300.0      # s

    def step(self, temperature: float, load: float, dt: float) -> float:
        target = self.ambient + self.rise * load * load
        return target + (temperature - target) * math.exp(-dt / self.tau)


@dataclass
class Battery:
    """The supply every servo shares: a 2S LiPo (8.4 V full) whose voltage
    falls with the charge drawn, linearly to `empty`, and sags under the
    current (internal resistance). Each servo draws its no-load current plus
    its load's share of the stall current (XL-320 at 7.4 V: 0.18 A, 1.1 A)."""

    full: float = 8.4          # V
    empty: float = 6.4         # V at capacity drawn
    capacity: float = 1.0      # Ah
    resistance: float = 0.1    # ohm
    idle_current: float = 0.18  # A a servo
    stall_current: float = 1.1  # A a servo
    drawn: float = 0.0         # Ah so far

    @classmethod
    def for_model(cls, model) -> 'Battery':
        """A LiPo of as many cells as the model's rated voltage asks for (3.7 V
        a cell: 2S for the XL-320, 3S for the XM430-W210), 4.2 V a cell full,
        3.2 V empty."""
        cells = max(1, round((model.rated_voltage or 7.4) / 3.7))
        return cls(full=4.2 * cells, empty=3.2 * cells)

    def step(self, loads: list[float], dt: float) -> float:
        """Draw for dt s; the voltage at the servos now."""
        current = sum(self.idle_current + (self.stall_current - self.idle_current) * min(abs(x), 1.0)
                      for x in loads)
        self.drawn += current * dt / 3600.0
        rest = self.full - (self.full - self.empty) * min(self.drawn / self.capacity, 1.0)
        return rest - self.resistance * current


class ServoMotion:
    """What the servos behind the control tables do: the pluggable part.

    The bus calls `advance` (under its lock) before it answers each packet, so
    what a read returns is up to date, and `apply` after a packet that wrote
    goals or torque, so they take effect at once."""

    def advance(self, servos: dict[int, EmulatedServo], now: float) -> None:
        """Set each servo's `present` (ticks) as of `now` (CLOCK_MONOTONIC s)."""

    def apply(self, servos: dict[int, EmulatedServo]) -> None:
        """Goals, torque or hardware errors changed."""

    def loads(self, servos: dict[int, EmulatedServo]) -> dict[int, float]:
        """Each servo's load now, a fraction of its stall torque: by default a
        third while it moves towards its goal, a twentieth while it holds."""
        return {i: (0.33 if abs(s.goal - s.present) > 0.5 else 0.05) if s.driving else 0.0
                for i, s in servos.items()}


class SpeedLimitedMotion(ServoMotion):
    """The default: each driving servo moves toward its goal at `speed` ticks/s."""

    def __init__(self, speed: float):
        self.speed = float(speed)
        self._t_last: float | None = None

    def advance(self, servos, now):
        dt = 0.0 if self._t_last is None else max(0.0, now - self._t_last)
        self._t_last = now
        for s in servos.values():
            if s.driving:
                err = s.goal - s.present
                move = min(abs(err), self.speed * dt)
                s.present += move if err > 0 else -move


class BusEmulator:
    """Servos on a pty; start() spawns the thread that answers the driver."""

    def __init__(self, model: str | ServoModel = 'xl320', ids=range(1, 9), speed_rad_s: float = 6.0,
                 initial_ticks: dict[int, float] | None = None, sync_read: bool | None = None,
                 motion: ServoMotion | None = None, torque_on: bool = False,
                 heat: Heat | None = None, battery: Battery | None = None):
        """`motion`: what moves the servos (default: SpeedLimitedMotion at
        speed_rad_s); `torque_on`: the servos start with torque enabled;
        `heat`, `battery`: how they warm up and what supplies them."""
        self.model = get_model(model) if isinstance(model, str) else model
        self.heat, self.battery = heat or Heat(), battery or Battery.for_model(self.model)
        self._t_health: float | None = None
        self.sync_read = self.model.sync_read if sync_read is None else sync_read
        self.motion = motion or SpeedLimitedMotion(speed_rad_s / self.model.rad_per_tick)
        self.servos = {i: EmulatedServo(i, self.model, float((initial_ticks or {}).get(i, self.model.center)),
                                        torque=torque_on) for i in ids}
        self.lock = threading.Lock()
        self._advance(time.monotonic())
        self.goal_log: list[tuple[float, dict[int, int]]] = []
        self.read_log: list[tuple[float, dict[int, int]]] = []
        self.instructions: list[tuple[float, int]] = []   # (time, instruction) of every packet
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self._parser = p.Parser()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- run -------------------------------------------------------------------
    def start(self) -> 'BusEmulator':
        self._thread = threading.Thread(target=self._run, name='bus-emulator', daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        self._stop.set()
        if self._thread:
            self._thread.join(2.0)
        for fd in (self._master, self._slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.close()

    def _run(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self._master], [], [], 0.05)
            if not ready:
                continue
            try:
                data = os.read(self._master, 4096)
            except OSError:
                return
            for pkt in self._parser.feed(data):
                reply = self._handle(pkt)
                if reply:
                    os.write(self._master, reply)

    # -- faults ------------------------------------------------------------------
    def set_silent(self, dxl_id: int, silent: bool = True) -> None:
        with self.lock:
            self.servos[dxl_id].silent = silent

    def set_garbled(self, dxl_id: int, garbled: bool = True) -> None:
        with self.lock:
            self.servos[dxl_id].garbled = garbled

    def set_hardware_error(self, dxl_id: int, bits: int = 0x20) -> None:
        """Bit 5 overload, 2 overheating, 0 input voltage (e-Manual, Hardware Error Status)."""
        with self.lock:
            self._advance(time.monotonic())
            s = self.servos[dxl_id]
            s.hw_error, s.torque = bits, False if bits else s.torque
            s._sync_table()
            self.motion.apply(self.servos)

    def clear_faults(self) -> None:
        with self.lock:
            for s in self.servos.values():
                s.silent = s.garbled = False
                s.hw_error = 0
            self.motion.apply(self.servos)

    def set_temperature(self, dxl_id: int, celsius: float) -> None:
        """A servo as hot as that now (it cools or warms from there)."""
        with self.lock:
            self._advance(time.monotonic())
            self.servos[dxl_id].temperature = float(celsius)
            self.servos[dxl_id]._sync_table()

    def set_battery(self, volts: float) -> None:
        """The battery's resting voltage now (a flat one, or a fresh one after a swap)."""
        with self.lock:
            self._advance(time.monotonic())
            b = self.battery
            b.drawn = b.capacity * (b.full - float(volts)) / (b.full - b.empty)
            self._advance(time.monotonic())

    def command(self, line: str) -> str:
        """A fault command as the standalone emulator takes it on stdin:
        `silent ID`, `error ID [BITS]`, `garble ID`, `clear`, `temperature ID C`,
        `battery V`. Returns 'ok' or why not."""
        cmd = line.split()
        try:
            if not cmd:
                return 'empty command'
            if cmd[0] == 'clear' and len(cmd) == 1:
                self.clear_faults()
                return 'ok'
            if cmd[0] == 'battery' and len(cmd) == 2:
                self.set_battery(float(cmd[1]))
                return 'ok'
            known = {'silent': (2,), 'error': (2, 3), 'garble': (2,), 'temperature': (3,)}
            if cmd[0] not in known or len(cmd) not in known[cmd[0]]:
                return (f'unknown: {line.strip()} (silent ID, error ID [BITS], garble ID, temperature ID C, '
                        'battery V, clear)')
            dxl_id = int(cmd[1])
            if dxl_id not in self.servos:
                return f'no servo {dxl_id} on this bus (ids {sorted(self.servos)})'
            if cmd[0] == 'silent':
                self.set_silent(dxl_id)
            elif cmd[0] == 'garble':
                self.set_garbled(dxl_id)
            elif cmd[0] == 'temperature':
                self.set_temperature(dxl_id, float(cmd[2]))
            else:
                self.set_hardware_error(dxl_id, int(cmd[2], 0) if len(cmd) > 2 else 0x20)
            return 'ok'
        except ValueError as e:
            return f'bad number in {line.strip()!r}: {e}'

    # -- inspection ------------------------------------------------------------
    def state(self, dxl_id: int) -> EmulatedServo:
        with self.lock:
            self._advance(time.monotonic())
            return self.servos[dxl_id]

    def goals(self) -> list[tuple[float, dict[int, int]]]:
        with self.lock:
            return list(self.goal_log)

    def reads(self) -> list[tuple[float, dict[int, int]]]:
        with self.lock:
            return list(self.read_log)

    # -- protocol ----------------------------------------------------------------
    def _reply(self, s: EmulatedServo, error: int, params: bytes = b'') -> bytes:
        pkt = p.status(s.dxl_id, error, params)
        if s.garbled:
            pkt = pkt[:-1] + bytes([pkt[-1] ^ 0x5A])
        return pkt

    def _advance(self, now: float) -> None:
        self.motion.advance(self.servos, now)
        dt = 0.0 if self._t_health is None else max(0.0, now - self._t_health)
        self._t_health = now
        loads = self.motion.loads(self.servos)
        voltage = self.battery.step(list(loads.values()), dt)
        for i, s in self.servos.items():
            s.load = loads[i]
            s.temperature = self.heat.step(s.temperature, s.load, dt)
            s.voltage = voltage
            s._sync_table()

    def _handle(self, pkt: p.Packet) -> bytes:
        now = time.monotonic()
        with self.lock:
            self.instructions.append((now, pkt.instruction))
            if not pkt.crc_ok:
                return b''  # the id itself may be corrupt: stay quiet, the master times out
            self._advance(now)
            reply = self._answer(pkt, now)
            if pkt.instruction in (p.WRITE, p.SYNC_WRITE):
                self.motion.apply(self.servos)
            return reply

    def _answer(self, pkt: p.Packet, now: float) -> bytes:
        if pkt.instruction == p.SYNC_WRITE:
            return self._sync_write(pkt, now)
        if pkt.instruction == p.SYNC_READ:
            return self._sync_read(pkt, now) if self.sync_read else b''
        s = self.servos.get(pkt.dxl_id)
        if s is None or s.silent:
            return b''
        if pkt.instruction == p.PING:
            return self._reply(s, s.error_byte, self.model.model_number.to_bytes(2, 'little') + b'\x2a')
        if pkt.instruction == p.READ and len(pkt.params) == 4:
            addr, n = _u16(pkt.params, 0), _u16(pkt.params, 2)
            err, data = s.read(addr, n)
            self._log_read(addr, n, {s.dxl_id: s}, now)
            return self._reply(s, err, data)
        if pkt.instruction == p.WRITE and len(pkt.params) >= 3:
            addr = _u16(pkt.params, 0)
            err = s.write(addr, pkt.params[2:])
            self._log_goal(addr, {s.dxl_id: pkt.params[2:]}, now, err)
            return self._reply(s, err)
        return self._reply(s, p.ERR_INSTRUCTION | s.error_byte)

    def _sync_write(self, pkt: p.Packet, now: float) -> bytes:
        addr, n = _u16(pkt.params, 0), _u16(pkt.params, 2)
        data = pkt.params[4:]
        written = {}
        for k in range(0, len(data) - n + 1, n + 1):
            dxl_id, chunk = data[k], data[k + 1:k + 1 + n]
            s = self.servos.get(dxl_id)
            if s is not None and not s.silent and s.write(addr, chunk) & 0x7F == 0:
                written[dxl_id] = chunk
        self._log_goal(addr, written, now, 0)
        return b''  # broadcast: no status packets

    def _sync_read(self, pkt: p.Packet, now: float) -> bytes:
        addr, n = _u16(pkt.params, 0), _u16(pkt.params, 2)
        out, answered = bytearray(), {}
        for dxl_id in pkt.params[4:]:
            s = self.servos.get(dxl_id)
            if s is None or s.silent:
                continue
            err, data = s.read(addr, n)
            out += self._reply(s, err, data)
            answered[dxl_id] = s
        self._log_read(addr, n, answered, now)
        return bytes(out)

    def _log_goal(self, addr: int, chunks: dict[int, bytes], now: float, err: int) -> None:
        g = self.model.reg('goal_position')
        if addr == g.address and chunks and err & 0x7F == 0:
            self.goal_log.append((now, {i: int.from_bytes(c[:g.size], 'little') for i, c in chunks.items()}))

    def _log_read(self, addr: int, n: int, servos: dict[int, EmulatedServo], now: float) -> None:
        r = self.model.reg('present_position')
        if servos and addr <= r.address and r.address + r.size <= addr + n:
            self.read_log.append((now, {i: int(round(s.present)) for i, s in servos.items()}))


def _u16(b: bytes, i: int) -> int:
    return b[i] | (b[i + 1] << 8)


def _parse_ids(text: str) -> list[int]:
    out = []
    for part in text.split(','):
        a, _, b = part.partition('-')
        out += list(range(int(a), int(b or a) + 1))
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--model', default='xl320')
    ap.add_argument('--ids', default='1-8', help='e.g. 1-8 or 1,2,5')
    ap.add_argument('--speed', type=float, default=6.0, help='servo speed, rad/s')
    ap.add_argument('--link', help='also make this symlink to the pty')
    args = ap.parse_args(argv)
    emu = BusEmulator(args.model, _parse_ids(args.ids), args.speed).start()
    if args.link:
        if os.path.islink(args.link):
            os.unlink(args.link)
        os.symlink(emu.port, args.link)
    print(emu.port, flush=True)
    try:
        for line in sys.stdin:
            if line.split():
                print(emu.command(line), flush=True)
        while not sys.stdin.isatty():  # stdin closed (e.g. started in the background): keep serving
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        emu.close()
        if args.link and os.path.islink(args.link):
            os.unlink(args.link)


if __name__ == '__main__':
    main()
