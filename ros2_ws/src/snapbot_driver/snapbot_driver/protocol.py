"""Dynamixel Protocol 2.0 framing for the servo side (the emulator).

The driver itself talks through the unmodified dynamixel_sdk; this module
is the independent implementation on the other end of the wire, written from
the ROBOTIS e-Manual (emanual.robotis.com/docs/en/dxl/protocol2): header
FF FF FD 00, id, 16-bit length (instruction + parameters + CRC), instruction,
parameters with byte stuffing (FF FF FD -> FF FF FD FD), CRC-16 (polynomial
0x8005, initial 0, not reflected) over everything before the CRC.
"""
from __future__ import annotations

from dataclasses import dataclass

HEADER = b'\xff\xff\xfd\x00'
BROADCAST_ID = 0xFE

PING, READ, WRITE, REBOOT = 0x01, 0x02, 0x03, 0x08
STATUS, SYNC_READ, SYNC_WRITE = 0x55, 0x82, 0x83

# Status packet error byte: bit 7 is the hardware alert, bits 0..6 a number.
ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC = 1, 2, 3
ERR_DATA_RANGE, ERR_DATA_LENGTH, ERR_DATA_LIMIT, ERR_ACCESS = 4, 5, 6, 7
ALERT = 0x80


def _table() -> list[int]:
    out = []
    for i in range(256):
        c = i << 8
        for _ in range(8):
            c = ((c << 1) ^ 0x8005) if c & 0x8000 else (c << 1)
        out.append(c & 0xFFFF)
    return out


_CRC_TABLE = _table()


def crc16(data: bytes | bytearray, crc: int = 0) -> int:
    for b in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ b) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert FD after every FF FF FD inside instruction + parameters."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if (body[i] == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF
                and i + 1 < len(body) and body[i + 1] == 0xFD):
            i += 1  # drop the stuffed FD
        i += 1
    return bytes(out)


def encode(dxl_id: int, instruction: int, params: bytes = b'') -> bytes:
    """A whole packet (instruction or status) with stuffing and CRC."""
    body = stuff(bytes([instruction]) + bytes(params))
    length = len(body) + 2
    head = HEADER + bytes([dxl_id, length & 0xFF, length >> 8])
    pkt = head + body
    c = crc16(pkt)
    return pkt + bytes([c & 0xFF, c >> 8])


def status(dxl_id: int, error: int, params: bytes = b'') -> bytes:
    return encode(dxl_id, STATUS, bytes([error]) + bytes(params))


@dataclass(frozen=True)
class Packet:
    dxl_id: int
    instruction: int
    params: bytes
    crc_ok: bool


class Parser:
    """Incremental: feed bytes, get whole packets; skips noise before a header."""

    def __init__(self) -> None:
        self.buf = bytearray()

    def feed(self, data: bytes) -> list[Packet]:
        self.buf += data
        out = []
        while True:
            start = self.buf.find(HEADER)
            if start < 0:
                del self.buf[:max(0, len(self.buf) - 3)]
                return out
            del self.buf[:start]
            if len(self.buf) < 7:
                return out
            length = self.buf[5] | (self.buf[6] << 8)
            total = 7 + length
            if length < 3 or length > 1024:
                del self.buf[:1]
                continue
            if len(self.buf) < total:
                return out
            raw = bytes(self.buf[:total])
            del self.buf[:total]
            crc_ok = crc16(raw[:-2]) == (raw[-2] | (raw[-1] << 8))
            body = unstuff(raw[7:-2])
            out.append(Packet(raw[4], body[0], body[1:], crc_ok))
