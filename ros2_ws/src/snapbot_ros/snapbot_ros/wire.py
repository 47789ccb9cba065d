"""Messages of a fixed layout, published as their serialized bytes.

rclpy's publish() of a message object first converts it field by field from
Python to C; for a PoseStamped or an Imu that costs twice what the
publishing itself does (docs/speed.md, messages as bytes). A message whose
strings and sequence lengths never change (a pose in a fixed frame, the joint states
of a fixed robot) has its fields at fixed offsets of its serialized form, so
it can be written there: rclpy's publish() of `bytes` sends them as they are.

The offsets are not derived from CDR's rules here but found on the message's
own serialization by rclpy: each field is set to a marker value, and where
its bytes appear is where it lives; then all of them are read back by
rclpy. What a subscriber gets is the message serialize_message() would have
sent (tests/workspace/test_wire.py)."""
from __future__ import annotations

import copy
import struct

from rclpy.serialization import deserialize_message, serialize_message

#: ROS field types by their struct code.
_CODES = {'double': 'd', 'float': 'f', 'int32': 'i', 'uint32': 'I', 'int64': 'q', 'uint64': 'Q'}


def _field(msg, path: str):
    """(owner, name, ROS type) of a dotted field path."""
    *owners, name = path.split('.')
    for part in owners:
        msg = getattr(msg, part)
    types = msg.get_fields_and_field_types()
    if name not in types:
        raise ValueError(f'{type(msg).__name__} has no field {name!r}')
    return msg, name, types[name]


def _code(ros_type: str, value) -> tuple[str, int]:
    """struct code and element count of a scalar, array or sequence field."""
    base = ros_type.split('<')[-1].rstrip('>').split('[')[0]
    if base not in _CODES:
        raise ValueError(f'field type {ros_type!r} is not a fixed-size number')
    count = 1 if ros_type == base else len(value)
    if count == 0:
        raise ValueError(f'{ros_type} field is empty: its layout would not hold values')
    return _CODES[base], count


class Wire:
    """A template message whose `paths` (dotted fields: numbers, or number
    arrays and sequences of the template's length) are written into its bytes.

        wire = Wire(PoseStamped(), 'header.stamp.sec', 'pose.position.x')
        publisher.publish(wire.pack(12, 0.5))
    """

    def __init__(self, template, *paths: str):
        if not paths:
            raise ValueError('a Wire needs at least one field')
        base = serialize_message(template)
        if base[:2] not in (b'\x00\x00', b'\x00\x01'):  # CDR big or little endian (the encapsulation)
            raise ValueError(f'unknown encapsulation {base[:2]!r}')
        order = '<' if base[1] == 1 else '>'
        self._buf = bytearray(base)
        self._fields: list[tuple[struct.Struct, int, int]] = []
        taken: set[int] = set()
        for path in paths:
            owner, name, ros_type = _field(template, path)
            code, count = _code(ros_type, getattr(owner, name))
            st = struct.Struct(f'{order}{count}{code}')
            offset = self._locate(template, path, st, count, base)
            span = set(range(offset, offset + st.size))
            if span & taken:
                raise ValueError(f'{path} overlaps another field')
            taken |= span
            self._fields.append((st, offset, count))
        self._check(template, paths)

    @staticmethod
    def _markers(st: struct.Struct, count: int, shift: int = 0) -> list:
        integer = st.format[-1] in 'iIqQ'
        # Exact in float32 too, so that a float field reads back equal.
        return [(0x3C5A17 + 31 * shift + i) if integer else (1234.5 + 31 * shift + i) for i in range(count)]

    @staticmethod
    def _set(msg, path: str, values: list) -> None:
        owner, name, _ = _field(msg, path)
        old = getattr(owner, name)
        setattr(owner, name, values if len(values) > 1 or not isinstance(old, (int, float)) else values[0])

    @classmethod
    def _locate(cls, template, path: str, st: struct.Struct, count: int, base: bytes) -> int:
        """Where the field's bytes are: set it to markers and find them, once."""
        marked = copy.deepcopy(template)
        markers = cls._markers(st, count)
        cls._set(marked, path, markers)
        data = serialize_message(marked)
        packed = st.pack(*markers)
        offset = data.find(packed)
        if len(data) != len(base) or offset < 0 or data.find(packed, offset + 1) >= 0:
            raise ValueError(f'{path}: no fixed place in the serialized message')
        return offset

    def _check(self, template, paths) -> None:
        """All fields at once, read back by rclpy: each where it was found, the
        rest of the template unchanged. (Byte for byte would not do: CDR's
        padding bytes are not written, so two serializations may differ there.)"""
        expected = copy.deepcopy(template)
        values = []
        for k, (path, (st, _, count)) in enumerate(zip(paths, self._fields)):
            v = self._markers(st, count, k + 1)
            self._set(expected, path, v)
            values.append(v if count > 1 else v[0])
        if deserialize_message(self.pack(*values), type(template)) != expected:
            raise ValueError(f'{type(template).__name__}: fields {paths} do not read back where they were found')

    def pack(self, *values) -> bytes:
        """The message's bytes with `values` (one per path: a number, or a
        sequence of the template's length) in their fields."""
        if len(values) != len(self._fields):
            raise ValueError(f'{len(self._fields)} values expected, got {len(values)}')
        buf = self._buf
        for (st, offset, count), v in zip(self._fields, values):
            if count == 1:
                st.pack_into(buf, offset, v)
            else:
                st.pack_into(buf, offset, *v)
        return bytes(buf)
