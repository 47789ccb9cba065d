"""The servo bus on the unmodified dynamixel_sdk, in ticks, one owner thread.

Every call checks both the communication result and each servo's error
byte, and reports faults per servo id: the SDK's GroupSyncRead fails as a
whole when one servo is silent, so on a failed sync read the ids that did
not answer are found with one READ each. Group objects are built once.
The port is not thread-safe; the first thread that uses the bus owns it and
any other thread is refused. The SDK busy-polls the port (pyserial timeout
0) while it waits for a reply; reads here first block in select() until the
reply starts, which takes the spin out of the wait.
"""
from __future__ import annotations

import select
import threading
from dataclasses import dataclass, field

import dynamixel_sdk as sdk
from dynamixel_sdk import port_handler

from snapbot_driver.servo_models import ServoModel

_ALERT = 0x80  # status error byte bit 7: the servo has a hardware error


class BusError(RuntimeError):
    """A bus operation that failed; `faults` maps servo id -> reason."""

    def __init__(self, what: str, faults: dict[int, str]):
        self.faults = dict(faults)
        detail = '; '.join(f'servo {i}: {r}' for i, r in sorted(self.faults.items()))
        super().__init__(f'{what}: {detail}' if detail else what)


@dataclass
class ReadResult:
    ticks: dict[int, int] = field(default_factory=dict)    # ids that answered cleanly
    faults: dict[int, str] = field(default_factory=dict)   # ids that did not, and why

    @property
    def ok(self) -> bool:
        return not self.faults


class ServoBus:
    """Goal/present positions in ticks for a fixed set of servo ids."""

    def __init__(self, port: str, baudrate: int, model: ServoModel, ids: list[int],
                 latency_timer_ms: float | None = None):
        self.model = model
        self.ids = [int(i) for i in ids]
        self.baudrate = int(baudrate)
        if latency_timer_ms is not None:
            # The SDK's packet timeout is 2 * LATENCY_TIMER + 2 ms + transfer time,
            # read from this module global at every call: it bounds how long a
            # silent servo blocks the bus (16 ms default, matching FTDI's latency).
            port_handler.LATENCY_TIMER = float(latency_timer_ms)
        self._port = sdk.PortHandler(port)
        self._ph = sdk.PacketHandler(model.protocol)
        self._pos = model.reg('present_position')
        self._goal = model.reg('goal_position')
        self._sync_read = sdk.GroupSyncRead(self._port, self._ph, self._pos.address, self._pos.size)
        self._sync_write = sdk.GroupSyncWrite(self._port, self._ph, self._goal.address, self._goal.size)
        for i in self.ids:
            self._sync_read.addParam(i)
            self._sync_write.addParam(i, [0] * self._goal.size)
        self._owner: int | None = None
        self.is_open = False

    # -- life cycle ----------------------------------------------------------------
    def open(self) -> None:
        """Open the port and ping every servo; raise BusError naming the missing ones."""
        self._own()
        try:
            opened = self._port.openPort()
        except (OSError, ValueError) as e:  # serial.SerialException is an OSError
            raise BusError(f'cannot open {self._port.getPortName()}: {e}', {}) from None
        if not opened:
            raise BusError(f'cannot open {self._port.getPortName()}', {})
        if not self._port.setBaudRate(self.baudrate):
            self._port.closePort()
            raise BusError(f'cannot set {self.baudrate} baud on {self._port.getPortName()}', {})
        self.is_open = True
        faults = {}
        for i in self.ids:
            number, res, err = self._ph.ping(self._port, i)
            why = self._why(res, err & ~_ALERT)
            if why:
                faults[i] = why
            elif number != self.model.model_number:
                faults[i] = f'model number {number}, expected {self.model.model_number} ({self.model.name})'
        if faults:
            raise BusError('servos missing or of the wrong model', faults)

    def close(self) -> None:
        if self.is_open:
            self._port.closePort()
        self.is_open = False

    # -- positions -------------------------------------------------------------------
    def read_positions(self) -> ReadResult:
        """Present positions; a servo's fault never hides the others' readings."""
        self._own()
        out = ReadResult()
        pending = list(self.ids)
        if self.model.sync_read:
            if self._sync_read.txPacket() == sdk.COMM_SUCCESS:
                self._wait_readable()
                # GroupSyncRead.rxPacket drops the error byte; read each reply
                # with the SDK's readRx to keep it.
                for k, i in enumerate(self.ids):
                    data, res, err = self._ph.readRx(self._port, i, self._pos.size)
                    if res != sdk.COMM_SUCCESS:
                        pending = self.ids[k:]
                        break
                    self._take(out, i, data, err)
                else:
                    pending = []
        for i in pending:  # no sync read, or find who is silent after a failed one
            data, res, err = self._read_block(i, self._pos.address, self._pos.size)
            why = self._why(res, 0)
            if why:
                out.faults[i] = why
            else:
                self._take(out, i, data, err)
        return out

    def write_goals(self, ticks: dict[int, int]) -> None:
        """One SYNC_WRITE of every goal (broadcast: servos send no status back,
        so their errors show up on the next read)."""
        self._own()
        missing = set(self.ids) - set(ticks)
        if missing:
            raise BusError('write_goals needs a goal for every servo', {i: 'no goal' for i in missing})
        for i in self.ids:
            t = int(ticks[i])
            if not 0 <= t <= self.model.max_tick:
                raise BusError('goal outside the servo range', {i: f'tick {t}'})
            self._sync_write.changeParam(i, list(t.to_bytes(self._goal.size, 'little')))
        res = self._sync_write.txPacket()
        if res != sdk.COMM_SUCCESS:
            raise BusError(f'sync write failed: {self._ph.getTxRxResult(res)}', {})

    # -- health --------------------------------------------------------------------------
    def read_health(self) -> dict[int, tuple[float, float, float] | str]:
        """Each servo's (temperature C, input voltage V, load as a signed fraction
        of the stall torque), or why it could not be read: one READ a servo of
        the block from the first health register to the last. {} for a model
        without them."""
        self._own()
        m = self.model
        if not all(m.has(n) for n in m.HEALTH):
            return {}
        regs = {n: m.reg(n) for n in m.HEALTH}
        start = min(r.address for r in regs.values())
        size = max(r.address + r.size for r in regs.values()) - start
        out: dict[int, tuple[float, float, float] | str] = {}
        for i in self.ids:
            data, res, err = self._read_block(i, start, size)
            why = self._why(res, err & ~_ALERT)
            if why:
                out[i] = why
                continue
            raw = {n: int.from_bytes(bytes(data[r.address - start:r.address - start + r.size]), 'little')
                   for n, r in regs.items()}
            out[i] = (float(raw['present_temperature']), raw['present_voltage'] * m.VOLT_PER_TICK,
                      m.decode_load(raw['present_load']))
        return out

    # -- torque and errors --------------------------------------------------------------
    def set_torque(self, on: bool, ids: list[int] | None = None) -> dict[int, str]:
        """Write Torque Enable to each servo; return the faults by id (empty: all done)."""
        self._own()
        reg = self.model.reg('torque_enable')
        faults = {}
        for i in (self.ids if ids is None else ids):
            res, err = self._ph.write1ByteTxRx(self._port, i, reg.address, int(bool(on)))
            # A servo in hardware error still obeys torque off; only torque on fails.
            why = self._why(res, err if on else err & ~_ALERT)
            if why:
                faults[i] = why
        return faults

    def read_hardware_error(self, dxl_id: int) -> tuple[int, str]:
        """(Hardware Error Status bits, '' or why it could not be read)."""
        self._own()
        reg = self.model.reg('hardware_error_status')
        value, res, err = self._ph.read1ByteTxRx(self._port, dxl_id, reg.address)
        why = self._why(res, err & ~_ALERT)
        return (0, why) if why else (int(value), '')

    # -- helpers ---------------------------------------------------------------------
    def _take(self, out: ReadResult, dxl_id: int, data, err: int) -> None:
        if err & _ALERT:
            bits, why = self.read_hardware_error(dxl_id)
            out.faults[dxl_id] = why or self.model.describe_hardware_error(bits)
        elif err:
            out.faults[dxl_id] = self._ph.getRxPacketError(err)
        else:
            out.ticks[dxl_id] = int.from_bytes(bytes(data[:self._pos.size]), 'little',
                                               signed=self._pos.size == 4)

    def _read_block(self, dxl_id: int, address: int, size: int) -> tuple[list, int, int]:
        """One READ: (data, communication result, error byte), waiting for the
        reply without spinning."""
        res = self._ph.readTx(self._port, dxl_id, address, size)
        if res != sdk.COMM_SUCCESS:
            return [], res, 0
        self._wait_readable()
        return self._ph.readRx(self._port, dxl_id, size)

    def _wait_readable(self) -> None:
        """Block (no CPU) until the reply starts or the SDK's packet timeout
        passes; the SDK then reads without spinning through the wait."""
        left = (self._port.packet_timeout - self._port.getTimeSinceStart()) / 1000.0
        try:
            select.select([self._port.ser.fileno()], [], [], max(0.0, left))
        except (AttributeError, OSError, ValueError):
            pass  # not a file-descriptor port: the SDK's own polling still works

    def _why(self, res: int, err: int) -> str:
        if res != sdk.COMM_SUCCESS:
            return {sdk.COMM_RX_TIMEOUT: 'no reply (timeout)',
                    sdk.COMM_RX_CORRUPT: 'corrupt reply'}.get(res, self._ph.getTxRxResult(res))
        if err & _ALERT:
            return 'hardware error'
        return self._ph.getRxPacketError(err) if err else ''

    def _own(self) -> None:
        me = threading.get_ident()
        if self._owner is None:
            self._owner = me
        elif self._owner != me:
            raise RuntimeError('the servo bus is owned by another thread')
