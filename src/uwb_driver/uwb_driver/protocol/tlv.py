# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""DWM1001 binary (TLV) API: request encoders, reply encoders and strict reply decoders.

Frames are ``type (u8), length (u8), value`` and all integers little-endian. A reply starts
with the status TLV ``40 01 <err>``; on success it is followed by the data TLVs:

* ``41 0D``: position, x, y, z (int32 mm) + quality (uint8);
* ``49 <len> <cnt>`` + cnt x 20 bytes (tag): anchor address (u16), distance (u32 mm), distance
  quality (u8), anchor x, y, z (int32 mm), anchor position quality (u8);
* ``48 <len> <cnt>`` + cnt x 13 bytes (anchor node): address (u64), distance (u32 mm), quality.

Decisions: a device position with quality 0 (what PANS sends without a fix, e.g. all zero) is
reported as ``position=None``; a distance of 0 mm is "no measurement" and is dropped (counted
as ``zero_range``). The status code names come from the PANS API guide (0 ok, 1 unknown command
or broken frame, 2 internal error, 3 invalid parameter, 4 busy, 5 operation not permitted).
``dwm_upd_rate_get``'s reply type (0x46) is taken from the PANS API guide and not verified on a
device.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from dataclasses import dataclass

from ..errors import ProtocolError
from .records import AnchorRange, DevicePosition

__all__ = [
    'CMD_LOC_GET',
    'CMD_POS_GET',
    'CMD_UPD_RATE_GET',
    'CMD_UPD_RATE_SET',
    'ERROR_NAMES',
    'TYPE_DISTANCES_ANCHOR',
    'TYPE_DISTANCES_TAG',
    'TYPE_POSITION',
    'TYPE_STATUS',
    'TYPE_UPD_RATE',
    'TlvReply',
    'decode_reply',
    'decode_tlvs',
    'encode_error_reply',
    'encode_loc_get_reply',
    'encode_pos_get_reply',
    'encode_tlv',
    'encode_upd_rate_get_reply',
    'error_reason',
    'request_loc_get',
    'request_pos_get',
    'request_upd_rate_get',
    'request_upd_rate_set',
]

CMD_POS_GET = 0x02
CMD_UPD_RATE_SET = 0x03
CMD_UPD_RATE_GET = 0x04
CMD_LOC_GET = 0x0C

TYPE_STATUS = 0x40
TYPE_POSITION = 0x41
TYPE_UPD_RATE = 0x46
TYPE_DISTANCES_ANCHOR = 0x48
TYPE_DISTANCES_TAG = 0x49

#: Status code -> reason-name suffix.
ERROR_NAMES = {
    1: 'unknown_command',
    2: 'internal',
    3: 'invalid_parameter',
    4: 'busy',
    5: 'not_permitted',
}

_POS = struct.Struct('<iiiB')
_TAG_DIST = struct.Struct('<HIBiiiB')
_ANCHOR_DIST = struct.Struct('<QIB')
_RATE = struct.Struct('<HH')


def error_reason(code: int) -> str:
    """Return the reject-reason name of a TLV status code, e.g. ``'tlv_error_1_unknown_command'``.

    Parameters
    ----------
    code : int
        Status byte of a ``40 01 <code>`` reply.

    Returns
    -------
    str
        The reason name.
    """
    name = ERROR_NAMES.get(code)
    return f'tlv_error_{code}_{name}' if name else f'tlv_error_{code}'


def encode_tlv(type_: int, value: bytes = b'') -> bytes:
    """Encode one TLV frame.

    Parameters
    ----------
    type_ : int
        Type byte 0-255.
    value : bytes
        At most 255 bytes.

    Returns
    -------
    bytes
        ``type, len(value), value``.
    """
    if not 0 <= type_ <= 0xFF:
        raise ProtocolError(f'TLV type {type_} out of range 0-255')
    if len(value) > 0xFF:
        raise ProtocolError(f'TLV value of {len(value)} bytes exceeds 255')
    return bytes((type_, len(value))) + bytes(value)


def decode_tlvs(data: bytes) -> list[tuple[int, bytes]]:
    """Split bytes into TLV frames, strictly.

    Parameters
    ----------
    data : bytes
        Concatenated frames.

    Returns
    -------
    list of (int, bytes)
        ``(type, value)`` pairs.

    Raises
    ------
    ProtocolError
        When the data ends inside a frame.
    """
    frames = []
    i = 0
    while i < len(data):
        if i + 2 > len(data):
            raise ProtocolError(f'truncated TLV header at byte {i}')
        type_, length = data[i], data[i + 1]
        if i + 2 + length > len(data):
            raise ProtocolError(
                f'truncated TLV 0x{type_:02X} at byte {i}: {length} value bytes declared, '
                f'{len(data) - i - 2} present')
        frames.append((type_, bytes(data[i + 2:i + 2 + length])))
        i += 2 + length
    return frames


def request_pos_get() -> bytes:
    """Return the ``dwm_pos_get`` request ``02 00``."""
    return encode_tlv(CMD_POS_GET)


def request_loc_get() -> bytes:
    """Return the ``dwm_loc_get`` request ``0C 00``."""
    return encode_tlv(CMD_LOC_GET)


def request_upd_rate_get() -> bytes:
    """Return the ``dwm_upd_rate_get`` request ``04 00``."""
    return encode_tlv(CMD_UPD_RATE_GET)


def request_upd_rate_set(moving_100ms: int, stationary_100ms: int) -> bytes:
    """Return the ``dwm_upd_rate_set`` request.

    Parameters
    ----------
    moving_100ms, stationary_100ms : int
        Update periods in units of 100 ms (1-65535).

    Returns
    -------
    bytes
        ``03 04 <u16> <u16>``.
    """
    for name, value in (('moving', moving_100ms), ('stationary', stationary_100ms)):
        if not 1 <= value <= 0xFFFF:
            raise ProtocolError(f'{name} update period {value} out of range 1-65535 (x 100 ms)')
    return encode_tlv(CMD_UPD_RATE_SET, _RATE.pack(moving_100ms, stationary_100ms))


def _mm(value_m: float) -> int:
    return int(round(value_m * 1000.0))


def encode_error_reply(code: int) -> bytes:
    """Return the status-only reply ``40 01 <code>`` (``code`` 0 is a bare OK)."""
    return encode_tlv(TYPE_STATUS, bytes((code,)))


def _encode_position(position: DevicePosition | None) -> bytes:
    if position is None:
        return encode_tlv(TYPE_POSITION, _POS.pack(0, 0, 0, 0))
    x, y, z = position.position_m
    return encode_tlv(TYPE_POSITION, _POS.pack(_mm(x), _mm(y), _mm(z), position.quality))


def encode_pos_get_reply(position: DevicePosition | None) -> bytes:
    """Encode a ``dwm_pos_get`` reply.

    Parameters
    ----------
    position : DevicePosition or None
        ``None`` encodes the no-fix reply (all zero, quality 0).

    Returns
    -------
    bytes
        ``40 01 00 41 0D`` + 13 bytes.
    """
    return encode_error_reply(0) + _encode_position(position)


def encode_loc_get_reply(position: DevicePosition | None, ranges: Sequence[AnchorRange], *,
                         anchor_node: bool = False) -> bytes:
    """Encode a ``dwm_loc_get`` reply.

    Parameters
    ----------
    position : DevicePosition or None
        The node position (``None``: zeros with quality 0).
    ranges : sequence of AnchorRange
        Distances; ``range_m`` 0 encodes "no measurement". Quality ``None`` encodes 100; an
        anchor without position encodes (0, 0, 0) with position quality 0.
    anchor_node : bool
        Encode the anchor-node layout (``48``, 13-byte entries) instead of the tag one (``49``).

    Returns
    -------
    bytes
        The reply.
    """
    if len(ranges) > 12:
        raise ProtocolError(f'{len(ranges)} distances do not fit in one TLV (at most 12)')
    body = bytearray((len(ranges),))
    for r in ranges:
        addr = int(r.anchor_id, 16)
        dist_mm = _mm(r.range_m)
        qf = 100 if r.quality is None else r.quality
        if anchor_node:
            body += _ANCHOR_DIST.pack(addr, dist_mm, qf)
        else:
            if r.anchor_position_m is None:
                ax = ay = az = 0
                aqf = 0
            else:
                ax, ay, az = (_mm(v) for v in r.anchor_position_m)
                aqf = 100
            body += _TAG_DIST.pack(addr & 0xFFFF, dist_mm, qf, ax, ay, az, aqf)
    type_ = TYPE_DISTANCES_ANCHOR if anchor_node else TYPE_DISTANCES_TAG
    return encode_error_reply(0) + _encode_position(position) + encode_tlv(type_, bytes(body))


def encode_upd_rate_get_reply(moving_100ms: int, stationary_100ms: int) -> bytes:
    """Encode a ``dwm_upd_rate_get`` reply (``40 01 00 46 04 <u16> <u16>``)."""
    return encode_error_reply(0) + encode_tlv(
        TYPE_UPD_RATE, _RATE.pack(moving_100ms, stationary_100ms))


@dataclass(frozen=True, slots=True)
class TlvReply:
    """A decoded TLV reply.

    Attributes
    ----------
    error_code : int
        Status byte (0 = ok).
    position : DevicePosition or None
        Device position (``None`` when absent or quality 0).
    ranges : tuple of AnchorRange
        Valid distances (0 mm entries dropped).
    zero_ranges : int
        Number of 0 mm ("no measurement") entries dropped.
    has_position : bool
        A ``41`` block was present.
    has_distances : bool
        A ``48``/``49`` block was present.
    anchor_node : bool
        The distances block was the anchor-node layout (``48``).
    update_rate_100ms : tuple of int or None
        ``(moving, stationary)`` of a ``dwm_upd_rate_get`` reply.
    """

    error_code: int
    position: DevicePosition | None = None
    ranges: tuple[AnchorRange, ...] = ()
    zero_ranges: int = 0
    has_position: bool = False
    has_distances: bool = False
    anchor_node: bool = False
    update_rate_100ms: tuple[int, int] | None = None


def _decode_position(value: bytes) -> DevicePosition | None:
    if len(value) != _POS.size:
        raise ProtocolError(f'position TLV has {len(value)} bytes, expected {_POS.size}')
    x, y, z, qf = _POS.unpack(value)
    if qf == 0:
        return None
    if qf > 100:
        raise ProtocolError(f'position quality {qf} out of range 0-100')
    return DevicePosition((x / 1000.0, y / 1000.0, z / 1000.0), qf)


def _decode_distances(type_: int, value: bytes) -> tuple[list[AnchorRange], int]:
    if not value:
        raise ProtocolError('empty distances TLV')
    count = value[0]
    entry = _TAG_DIST if type_ == TYPE_DISTANCES_TAG else _ANCHOR_DIST
    expected = 1 + count * entry.size
    if len(value) != expected:
        raise ProtocolError(
            f'distances TLV 0x{type_:02X} has {len(value)} bytes, expected {expected} '
            f'for {count} entries')
    ranges = []
    zeros = 0
    for k in range(count):
        fields = entry.unpack_from(value, 1 + k * entry.size)
        if type_ == TYPE_DISTANCES_TAG:
            addr, dist_mm, qf, ax, ay, az, _aqf = fields
            anchor_position = (ax / 1000.0, ay / 1000.0, az / 1000.0)
        else:
            addr, dist_mm, qf = fields
            anchor_position = None
        if dist_mm == 0:
            zeros += 1
            continue
        ranges.append(AnchorRange(f'{addr & 0xFFFF:04X}', anchor_position, dist_mm / 1000.0,
                                  qf if qf <= 100 else None))
    return ranges, zeros


def decode_reply(data: bytes) -> TlvReply:
    """Decode one complete reply strictly.

    Parameters
    ----------
    data : bytes
        The reply: ``40 01 <err>`` followed (on success) by data TLVs.

    Returns
    -------
    TlvReply
        The decoded reply; an error reply has ``error_code != 0`` and no data.

    Raises
    ------
    ProtocolError
        On a truncated or malformed reply, an unknown data TLV, or data after an error status.
    """
    frames = decode_tlvs(data)
    if not frames or frames[0][0] != TYPE_STATUS or len(frames[0][1]) != 1:
        raise ProtocolError('reply does not start with the status TLV 40 01 <err>')
    code = frames[0][1][0]
    if code != 0:
        if len(frames) > 1:
            raise ProtocolError(f'data after error status {code}')
        return TlvReply(error_code=code)
    position = None
    ranges: list[AnchorRange] = []
    zeros = 0
    has_position = has_distances = anchor_node = False
    rate = None
    for type_, value in frames[1:]:
        if type_ == TYPE_POSITION and not has_position:
            position = _decode_position(value)
            has_position = True
        elif type_ in (TYPE_DISTANCES_TAG, TYPE_DISTANCES_ANCHOR) and not has_distances:
            ranges, zeros = _decode_distances(type_, value)
            has_distances = True
            anchor_node = type_ == TYPE_DISTANCES_ANCHOR
        elif type_ == TYPE_UPD_RATE and rate is None and len(value) == _RATE.size:
            rate = _RATE.unpack(value)
        else:
            raise ProtocolError(f'unexpected TLV 0x{type_:02X} ({len(value)} bytes) in reply')
    return TlvReply(code, position, tuple(ranges), zeros, has_position, has_distances,
                    anchor_node, rate)
