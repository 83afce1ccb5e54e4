# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Incremental parsers of the DWM1001 serial byte stream.

:class:`StreamParser` takes shell text (``lec``/``les``/``lep``/listener, ``si``, ``la``) in
arbitrary chunks, :class:`TlvStreamParser` binary TLV replies. Both are fed
``feed(data, stamp_ns)`` with the host arrival stamp of each read, return
:class:`~.records.EpochRecord` objects (or, with ``feed_events``, one
:class:`~.records.LineEvent` per line/reply for ``/uwb/raw``), never raise on device data, and
keep counters:

* ``rejects`` — what was dropped, by reason (see :mod:`.shell` and :mod:`.tlv` for the names);
* ``stats`` — informational counts (``lines``, ``epochs``, ``epochs_<source>``, ``ranges``,
  ``no_fix``, ``info_lines``, ``ignored_lines``, ``echo_prefix``, ``glued_lines``,
  ``non_ascii``, ``anchor_position_changes``, ``tlv_skipped_bytes``).

Line splitting: any of CR, LF, CRLF, LFCR ends a line; empty lines vanish. A line is stamped
with the stamp of the read that delivered its first byte that is not part of a prompt (a prompt
left waiting in the buffer does not age the next line). A line longer than ``max_line_bytes``
without an end is dropped as ``line_too_long`` up to the next line end. Bytes that are not
ASCII become U+FFFD (stat ``non_ascii``), so a corrupted token fails validation instead of
being mis-read.

Neither parser reads a clock or a file: stamps come in, records go out.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections import Counter

from ..errors import ProtocolError
from . import tlv
from .records import (
    SOURCE_TLV_LOC,
    SOURCE_TLV_POS,
    DeviceInfo,
    EpochRecord,
    LineEvent,
)
from .shell import parse_shell_line

__all__ = ['TLV_RAW_PREFIX', 'StreamParser', 'TlvStreamParser', 'parse_raw']

#: Prefix of the ``raw`` text of a TLV reply (``'tlv:'`` + lower-case hex).
TLV_RAW_PREFIX = 'tlv:'

_EOL = re.compile(rb'[\r\n]')
_BLANK = re.compile(rb'(?:dwm>|\s)*\Z')
_LABEL_ID = re.compile(r'DW[0-9A-Fa-f]{4}\Z')


class _Counters:
    """Shared counter and anchor bookkeeping."""

    def __init__(self, tag_id: str | None) -> None:
        self._configured_tag_id = tag_id.upper() if tag_id else None
        self.rejects: Counter[str] = Counter()
        self.stats: Counter[str] = Counter()
        self.anchors: dict[str, tuple[float, float, float]] = {}
        self.device_info = DeviceInfo()

    @property
    def tag_id(self) -> str | None:
        """The configured tag id, else the one learned from ``si``, else ``None``."""
        return self._configured_tag_id or self.device_info.tag_id

    def _note_anchor(self, anchor_id: str, position_m: tuple[float, float, float]) -> None:
        old = self.anchors.get(anchor_id)
        if old is not None and max(
                abs(a - b) for a, b in zip(old, position_m, strict=True)) > 0.005:
            self.stats['anchor_position_changes'] += 1
        self.anchors[anchor_id] = position_m

    def _note_records(self, records, note_anchors: bool = False) -> None:
        for rec in records:
            self.stats['epochs'] += 1
            self.stats[f'epochs_{rec.source}'] += 1
            self.stats['ranges'] += len(rec.ranges)
            if not note_anchors:
                continue
            for r in rec.ranges:
                if r.anchor_position_m is not None and all(
                        math.isfinite(v) for v in r.anchor_position_m):
                    self._note_anchor(r.anchor_id, r.anchor_position_m)

    def counters(self) -> dict[str, int]:
        """Return a merged snapshot ``{'reject.<reason>': n, '<stat>': n}`` for diagnostics."""
        out = {f'reject.{k}': v for k, v in sorted(self.rejects.items())}
        out.update(sorted(self.stats.items()))
        return out


class StreamParser(_Counters):
    """Incremental parser of PANS shell output.

    Parameters
    ----------
    tag_id : str or None
        Tag id to put on tag records. ``None``: learn it from ``si`` output (the low 16 bits
        of ``addr=``), until then records carry ``tag_id=None``.
    max_line_bytes : int
        Longest accepted line; longer ones are dropped as ``line_too_long``.

    Attributes
    ----------
    rejects, stats : collections.Counter
        See the module docstring.
    anchors : dict
        Last position reported for each anchor id [m]: by ``la`` and by the well-formed anchor
        groups of accepted ``lec``/``les`` lines (a group whose 0.00 range was dropped
        included; nothing from a rejected line).
    device_info : DeviceInfo
        What ``si`` output said.
    """

    def __init__(self, tag_id: str | None = None, *, max_line_bytes: int = 4096) -> None:
        super().__init__(tag_id)
        self._max_line_bytes = int(max_line_bytes)
        self._buf = bytearray()
        self._buf_stamp_ns: int | None = None
        self._discarding = False

    @property
    def pending_bytes(self) -> int:
        """Bytes of an unfinished line held in the buffer."""
        return len(self._buf)

    def reset(self) -> None:
        """Forget a partial line (call after a reconnect); counters are kept."""
        self._buf.clear()
        self._buf_stamp_ns = None
        self._discarding = False

    def feed(self, data: bytes, stamp_ns: int) -> list[EpochRecord]:
        """Feed bytes; return the records of the lines they completed.

        Parameters
        ----------
        data : bytes
            Bytes as read from the port (any chunking).
        stamp_ns : int
            Arrival stamp of this read [ns].

        Returns
        -------
        list of EpochRecord
            Records, in stream order.
        """
        return [rec for ev in self.feed_events(data, stamp_ns) for rec in ev.records]

    def feed_events(self, data: bytes, stamp_ns: int) -> list[LineEvent]:
        """Feed bytes; return one event per completed non-empty line.

        Parameters
        ----------
        data : bytes
            Bytes as read from the port.
        stamp_ns : int
            Arrival stamp of this read [ns].

        Returns
        -------
        list of LineEvent
            Events in stream order (see :class:`~.records.LineEvent`).
        """
        events: list[LineEvent] = []
        data = bytes(data)
        pos = 0
        n = len(data)
        while pos <= n:
            m = _EOL.search(data, pos)
            end = m.start() if m is not None else n
            piece = data[pos:end]
            if piece:
                # a line is stamped by its first non-prompt piece (a waiting prompt is not)
                if ((not self._buf or _BLANK.match(self._buf))
                        and (not _BLANK.match(piece) or self._buf_stamp_ns is None)):
                    self._buf_stamp_ns = stamp_ns
                if not self._discarding:
                    self._buf += piece
                    if len(self._buf) > self._max_line_bytes:
                        head = self._buf[:80].decode('ascii', errors='replace')
                        self.rejects['line_too_long'] += 1
                        self.stats['lines'] += 1
                        first_ns = (self._buf_stamp_ns if self._buf_stamp_ns is not None
                                    else stamp_ns)
                        events.append(LineEvent(first_ns, head, 'rejected', (),
                                                ('line_too_long',)))
                        self._buf.clear()
                        self._buf_stamp_ns = None
                        self._discarding = True
            if m is None:
                break
            if self._discarding:
                self._discarding = False
            elif self._buf:
                ev = self._line(bytes(self._buf), self._buf_stamp_ns
                                if self._buf_stamp_ns is not None else stamp_ns)
                if ev is not None:
                    events.append(ev)
            self._buf.clear()
            self._buf_stamp_ns = None
            pos = end + 1
        return events

    def flush(self) -> list[LineEvent]:
        """Parse a pending unfinished line as if its line end had arrived (end of a log).

        Returns
        -------
        list of LineEvent
            Zero or one event.
        """
        events = []
        if self._buf and not self._discarding:
            ev = self._line(bytes(self._buf), self._buf_stamp_ns or 0)
            if ev is not None:
                events.append(ev)
        self.reset()
        return events

    def _line(self, line: bytes, stamp_ns: int) -> LineEvent | None:
        text = line.decode('ascii', errors='replace')
        result = parse_shell_line(text, stamp_ns, self.tag_id)
        if result.kind == 'empty':
            return None
        self.stats['lines'] += 1
        self.rejects.update(result.reasons)
        self.stats.update(result.stats)
        if result.kind == 'info':
            self.stats['info_lines'] += 1
            if result.info:
                self.device_info = dataclasses.replace(self.device_info, **result.info)
                label = self.device_info.label or ''
                if self.device_info.tag_id is None and _LABEL_ID.match(label):
                    self.device_info = dataclasses.replace(self.device_info,
                                                           tag_id=label[2:].upper())
        elif result.kind == 'ignored':
            self.stats['ignored_lines'] += 1
        if result.kind in ('epoch', 'info'):  # not from a rejected (mangled) line
            for anchor_id, xyz in result.anchors.items():
                self._note_anchor(anchor_id, xyz)
        self._note_records(result.records)
        return LineEvent(stamp_ns, text, result.kind, tuple(result.records),
                         tuple(result.reasons))


class TlvStreamParser(_Counters):
    """Incremental parser of binary TLV replies.

    A reply is ``40 01 <err>`` plus, on success, the data TLVs. Because a ``dwm_pos_get``
    reply is a prefix of a ``dwm_loc_get`` one, a reply whose end is ambiguous is held until
    the next byte arrives, until :meth:`expect` said which request it answers, or until
    :meth:`flush`. Bytes outside a reply are skipped (``tlv_resync``, one count per skipped run).

    Parameters
    ----------
    tag_id : str or None
        Tag id to put on the records (the binary replies do not carry it).

    Attributes
    ----------
    rejects, stats, anchors, device_info
        As for :class:`StreamParser`.
    """

    def __init__(self, tag_id: str | None = None) -> None:
        super().__init__(tag_id)
        self._buf = bytearray()
        self._buf_stamp_ns: int | None = None
        self._expected: int | None = None

    @property
    def pending_bytes(self) -> int:
        """Bytes of an unfinished reply held in the buffer."""
        return len(self._buf)

    def expect(self, command: int | None) -> None:
        """Say which request the next reply answers (``tlv.CMD_*``), or ``None`` for unknown.

        Parameters
        ----------
        command : int or None
            The command type byte written to the device.
        """
        self._expected = command

    def reset(self) -> None:
        """Forget a partial reply and the expectation (after a reconnect)."""
        self._buf.clear()
        self._buf_stamp_ns = None
        self._expected = None

    def feed(self, data: bytes, stamp_ns: int) -> list[EpochRecord]:
        """Feed bytes; return the records of the replies they completed.

        Parameters
        ----------
        data : bytes
            Bytes as read from the port.
        stamp_ns : int
            Arrival stamp of this read [ns].

        Returns
        -------
        list of EpochRecord
            Records in stream order.
        """
        return [rec for ev in self.feed_events(data, stamp_ns) for rec in ev.records]

    def feed_events(self, data: bytes, stamp_ns: int) -> list[LineEvent]:
        """Feed bytes; return one event per completed reply.

        Parameters
        ----------
        data : bytes
            Bytes as read from the port.
        stamp_ns : int
            Arrival stamp of this read [ns].

        Returns
        -------
        list of LineEvent
            Events (``'epoch'``, ``'tlv_ok'``, ``'tlv_error'``, ``'rejected'``).
        """
        if data:
            if not self._buf:
                self._buf_stamp_ns = stamp_ns
            self._buf += data
        return self._parse(final=False, stamp_ns=stamp_ns)

    def flush(self) -> list[LineEvent]:
        """Complete a held reply (end of a log or a reply timeout); drop a truncated one.

        Returns
        -------
        list of LineEvent
            Events for what was held.
        """
        return self._parse(final=True, stamp_ns=self._buf_stamp_ns or 0)

    def _frame_end(self, b: bytearray, i: int, final: bool) -> tuple[str, int]:
        """Return ('wait'|'done'|'truncated', end) for the TLV at ``i``, needing its full size."""
        if i + 2 <= len(b):
            end = i + 2 + b[i + 1]
            if end <= len(b):
                return 'done', end
        return ('truncated' if final else 'wait'), i

    def _reply_end(self, b: bytearray, final: bool) -> tuple[str, int]:
        """Find the end of the OK reply at the start of ``b`` (status TLV already checked)."""
        expected = self._expected
        i = 3
        if i >= len(b):
            if final or expected not in (None, tlv.CMD_POS_GET, tlv.CMD_LOC_GET):
                return 'done', i
            return 'wait', i
        t = b[i]
        if t == tlv.TYPE_POSITION:
            state, end = self._frame_end(b, i, final)
            if state != 'done':
                return state, i
            i = end
            if expected == tlv.CMD_POS_GET:
                return 'done', i
            if i >= len(b):
                return ('done' if final else 'wait'), i
            t = b[i]
        if t in (tlv.TYPE_DISTANCES_TAG, tlv.TYPE_DISTANCES_ANCHOR, tlv.TYPE_UPD_RATE):
            return self._frame_end(b, i, final)
        return 'done', i

    def _parse(self, final: bool, stamp_ns: int) -> list[LineEvent]:
        events: list[LineEvent] = []
        b = self._buf
        while b:
            reply_stamp = self._buf_stamp_ns if self._buf_stamp_ns is not None else stamp_ns
            if b[0] != tlv.TYPE_STATUS or (len(b) >= 2 and b[1] != 0x01):
                idx = b.find(bytes((tlv.TYPE_STATUS,)), 1)
                skip = idx if idx > 0 else len(b)
                self.rejects['tlv_resync'] += 1
                self.stats['tlv_skipped_bytes'] += skip
                del b[:skip]
                self._buf_stamp_ns = stamp_ns
                continue
            if len(b) < 3:
                if final:
                    events.append(self._reject(b, len(b), reply_stamp, 'tlv_truncated'))
                break
            code = b[2]
            if code != 0:
                reason = tlv.error_reason(code)
                self.rejects[reason] += 1
                events.append(LineEvent(reply_stamp, TLV_RAW_PREFIX + bytes(b[:3]).hex(),
                                        'tlv_error', (), (reason,)))
                del b[:3]
                self._expected = None
                self._buf_stamp_ns = stamp_ns
                continue
            state, end = self._reply_end(b, final)
            if state == 'wait':
                break
            if state == 'truncated':
                events.append(self._reject(b, len(b), reply_stamp, 'tlv_truncated'))
                break
            events.append(self._reply(bytes(b[:end]), reply_stamp))
            del b[:end]
            self._expected = None
            self._buf_stamp_ns = stamp_ns
        if not b:
            self._buf_stamp_ns = None
        return events

    def _reject(self, b: bytearray, n: int, stamp_ns: int, reason: str) -> LineEvent:
        self.rejects[reason] += 1
        ev = LineEvent(stamp_ns, TLV_RAW_PREFIX + bytes(b[:n]).hex(), 'rejected', (), (reason,))
        del b[:n]
        return ev

    def _reply(self, data: bytes, stamp_ns: int) -> LineEvent:
        raw = TLV_RAW_PREFIX + data.hex()
        self.stats['lines'] += 1
        try:
            reply = tlv.decode_reply(data)
        except ProtocolError:
            self.rejects['tlv_malformed'] += 1
            return LineEvent(stamp_ns, raw, 'rejected', (), ('tlv_malformed',))
        if reply.update_rate_100ms is not None:
            self.device_info = dataclasses.replace(
                self.device_info, update_rate_moving_100ms=reply.update_rate_100ms[0],
                update_rate_stationary_100ms=reply.update_rate_100ms[1])
        if not reply.has_position and not reply.has_distances:
            return LineEvent(stamp_ns, raw, 'tlv_ok')
        reasons = ('zero_range',) * reply.zero_ranges
        self.rejects.update(reasons)
        if reply.position is None:
            self.stats['no_fix'] += 1
        if not reply.ranges and reply.position is None:
            self.rejects['empty_epoch'] += 1
            return LineEvent(stamp_ns, raw, 'rejected', (), (*reasons, 'empty_epoch'))
        source = SOURCE_TLV_LOC if reply.has_distances else SOURCE_TLV_POS
        rec = EpochRecord(stamp_ns, source, self.tag_id, reply.ranges, reply.position, raw,
                          warnings=reasons)
        self._note_records([rec], note_anchors=True)
        return LineEvent(stamp_ns, raw, 'epoch', (rec,), reasons)


def parse_raw(raw: str, stamp_ns: int, tag_id: str | None = None) -> list[LineEvent]:
    """Re-parse one recorded ``raw`` string (a ``/uwb/raw`` message) on its own.

    Parameters
    ----------
    raw : str
        A shell line, or ``'tlv:'`` + hex of a TLV reply.
    stamp_ns : int
        Stamp to give the records [ns].
    tag_id : str or None
        Tag id for tag records.

    Returns
    -------
    list of LineEvent
        The events (empty for a blank line). Never raises; bad hex is a ``'rejected'`` event
        with reason ``tlv_malformed``.
    """
    if raw.startswith(TLV_RAW_PREFIX):
        try:
            data = bytes.fromhex(raw[len(TLV_RAW_PREFIX):])
        except ValueError:
            return [LineEvent(stamp_ns, raw, 'rejected', (), ('tlv_malformed',))]
        parser = TlvStreamParser(tag_id)
        return parser.feed_events(data, stamp_ns) + parser.flush()
    parser = StreamParser(tag_id)
    return parser.feed_events(raw.encode('utf-8', errors='replace') + b'\n', stamp_ns)
