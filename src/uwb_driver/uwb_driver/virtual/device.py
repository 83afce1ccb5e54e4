# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""The virtual DWM1001 as a pure state machine: bytes and device time in, bytes out.

:class:`VirtualDwm1001` behaves like a PANS tag (or, with ``role='listener'``, a listener) on
its UART:

* starts in binary mode; answers ``dwm_pos_get`` (0x02), ``dwm_loc_get`` (0x0C),
  ``dwm_upd_rate_set`` (0x03) and ``dwm_upd_rate_get`` (0x04); any other frame or text gets
  ``40 01 01`` (one per run of text bytes); a wrong length gets ``40 01 03``; a frame left
  incomplete for ``frame_timeout_s`` (default 50 ms — the real UART drops it after ~0.8 ms,
  a pseudo-terminal cannot promise that timing) is dropped with ``40 01 01``;
* two CRs within 1 s (no other frame in between) enter the shell: banner, ``dwm> `` prompt;
* the shell echoes what is typed (backspace works), and knows ``lec``, ``les``, ``lep``
  (toggles; several may be on), ``si``, ``la``, ``help``/``?``, ``quit`` (back to binary mode;
  streams stay on and resume on re-entry, as on PANS); other input prints
  ``Unknown command`` (our choice, PANS' wording is not documented here);
* epochs happen every ``1 / rate_hz`` of device time whatever the mode. When the caller is late
  the missed epochs are skipped (counted in :attr:`VirtualDwm1001.skipped_epochs`), never
  bursted;
* :meth:`VirtualDwm1001.power_cycle` models an unplug of a USB-powered tag: binary mode, streams
  off, input discarded; device time continues.

Stationary detection, sleep, BLE and the other shell commands are not simulated. The listener
role answers ``lep`` with one listener line per epoch for its single simulated tag.
"""

from __future__ import annotations

import math
import struct

from ..errors import VirtualDeviceError
from ..protocol import tlv
from ..protocol.format import format_lec, format_lep, format_les, format_listener_lep
from ..protocol.records import DevicePosition
from .model import SimEpoch, TagSimulator
from .trajectory import AT_END_CHOICES, Trajectory

__all__ = ['BANNER', 'PROMPT', 'VirtualDwm1001']

PROMPT = b'dwm> '
BANNER = (b'\r\n\r\nDWM1001 TWR Real Time Location System\r\n\r\n'
          b'Copyright :  2016-2019 LEAPS and Decawave\r\n'
          b'License   :  Please visit https://decawave.com/dwm1001_license\r\n'
          b'Compiled  :  virtual DWM1001 (uwb_driver)\r\n\r\n'
          b'Help      :  ? or help\r\n\r\n')
_HELP = (b'Usage: <command> [arg0] [arg1]\r\n'
         b'Build-in commands:\r\n\r\n'
         b'** Command group: Base **\r\n'
         b'?          help\r\n'
         b'help       help\r\n'
         b'quit       quit\r\n\r\n'
         b'** Command group: LE **\r\n'
         b'lec        Show meas. and pos. in CSV\r\n'
         b'les        Show meas. and pos.\r\n'
         b'lep        Show pos. in CSV\r\n\r\n'
         b'** Command group: API **\r\n'
         b'la         Show AN list\r\n'
         b'si         System info\r\n')
#: Value length of each request answered; another length gets ``40 01 03``.
_REQUEST_LENGTH = {tlv.CMD_POS_GET: 0, tlv.CMD_UPD_RATE_SET: 4, tlv.CMD_UPD_RATE_GET: 0,
                   tlv.CMD_LOC_GET: 0}
_STREAM_ORDER = ('lec', 'les', 'lep')


class VirtualDwm1001:
    """A simulated PANS tag.

    Parameters
    ----------
    simulator : TagSimulator
        Range and position model.
    trajectory : Trajectory
        True path; device time 0 is the first sample.
    rate_hz : float
        Update rate (PANS: at most 10 Hz; higher rates model custom firmware).
    tag_id : str
        16-bit address, 4 hex digits.
    at_end : str
        ``'loop'``, ``'hold'`` or ``'exit'`` (:attr:`finished` becomes true).
    role : str
        ``'tag'`` or ``'listener'``.
    start_mode : str
        ``'binary'`` (as PANS) or ``'shell'``.
    start_streams : iterable of str
        Streams on at start.
    frame_timeout_s : float
        Incomplete binary frames are dropped after this long.

    Attributes
    ----------
    mode : str
        ``'binary'`` or ``'shell'``.
    streams : set of str
        Streams toggled on.
    latest : SimEpoch or None
        Last epoch.
    epochs : int
        Epochs simulated.
    skipped_epochs : int
        Epochs skipped because the caller was late.
    finished : bool
        The trajectory ended with ``at_end='exit'``.
    """

    def __init__(self, simulator: TagSimulator, trajectory: Trajectory, *,
                 rate_hz: float = 10.0, tag_id: str = '4D18', at_end: str = 'loop',
                 role: str = 'tag', start_mode: str = 'binary', start_streams=(),
                 frame_timeout_s: float = 0.05, boot_time_s: float = 5.0) -> None:
        if not (math.isfinite(rate_hz) and 0 < rate_hz <= 1000):
            raise VirtualDeviceError(f'rate_hz {rate_hz} out of range (0, 1000]')
        if at_end not in AT_END_CHOICES:
            raise VirtualDeviceError(f'at_end must be one of {", ".join(AT_END_CHOICES)}')
        if role not in ('tag', 'listener'):
            raise VirtualDeviceError("role must be 'tag' or 'listener'")
        if start_mode not in ('binary', 'shell'):
            raise VirtualDeviceError("start_mode must be 'binary' or 'shell'")
        try:
            addr = int(tag_id, 16)
        except ValueError:
            addr = -1
        if len(tag_id) != 4 or not 0 <= addr <= 0xFFFF:
            raise VirtualDeviceError(f'tag id {tag_id!r} is not 4 hex digits')
        bad = set(start_streams) - set(_STREAM_ORDER)
        if bad:
            raise VirtualDeviceError(f'unknown stream(s) {sorted(bad)}')
        self.simulator = simulator
        self.trajectory = trajectory
        self.tag_id = tag_id.upper()
        self.address = 'DECA00000000' + self.tag_id
        self.at_end = at_end
        self.role = role
        self.mode = start_mode
        self.streams: set[str] = set(start_streams)
        self.latest: SimEpoch | None = None
        self.epochs = 0
        self.skipped_epochs = 0
        self.finished = False
        self._period_s = 1.0 / rate_hz
        self._base_s = 0.0
        self._slot = 0
        self._index = 0
        self._frame_timeout_s = frame_timeout_s
        self._boot_s = boot_time_s
        self._bin = bytearray()
        self._bin_since_s: float | None = None
        self._last_cr_s: float | None = None
        self._line = bytearray()

    # -- timing -------------------------------------------------------------------------------

    @property
    def rate_hz(self) -> float:
        """Current update rate [Hz]."""
        return 1.0 / self._period_s

    @property
    def _period_100ms(self) -> int:
        return max(1, round(self._period_s * 10))

    @property
    def _next_epoch_s(self) -> float:
        return self._base_s + self._slot * self._period_s

    def next_event_s(self) -> float:
        """Device time at which :meth:`tick` next has work [s]."""
        t = self._next_epoch_s
        if self._bin_since_s is not None:
            t = min(t, self._bin_since_s + self._frame_timeout_s)
        return t

    def tick(self, now_s: float) -> bytes:
        """Run due epochs and timeouts; return the bytes the device sends.

        Parameters
        ----------
        now_s : float
            Device time [s] (monotonic, from start).

        Returns
        -------
        bytes
            Stream output (shell mode) and timeout replies.
        """
        out = bytearray()
        if (self._bin_since_s is not None and self._bin
                and now_s - self._bin_since_s >= self._frame_timeout_s):
            self._bin.clear()
            self._bin_since_s = None
            out += tlv.encode_error_reply(1)
        now_s += 1e-9  # float slack: an epoch due at 1.5 s runs at tick(1.5)
        if self.finished or now_s < self._next_epoch_s:
            return bytes(out)
        behind = int((now_s - self._next_epoch_s) // self._period_s)
        if behind > 0:
            self.skipped_epochs += behind
            self._index += behind
            self._slot += behind
        t = self._next_epoch_s
        self._slot += 1
        true_pos = self.trajectory.position_at(t, self.at_end)
        if true_pos is None:
            self.finished = True
            return bytes(out)
        epoch = self.simulator.epoch(self._index, t, true_pos)
        self._index += 1
        self.epochs += 1
        self.latest = epoch
        if self.mode == 'shell':
            out += self._stream_lines(epoch)
        return bytes(out)

    def _stream_lines(self, epoch: SimEpoch) -> bytes:
        out = bytearray()
        for name in _STREAM_ORDER:
            if name not in self.streams:
                continue
            if name == 'lec':
                out += format_lec(epoch.ranges, epoch.position).encode() + b'\r\n'
            elif name == 'les':
                le_us = 2500 + (epoch.index * 37) % 1200
                out += format_les(epoch.ranges, epoch.position, le_us).encode() + b'\r\n'
            elif epoch.position is not None:
                if self.role == 'listener':
                    line = format_listener_lep(0, self.tag_id, epoch.position)
                else:
                    line = format_lep(epoch.position)
                out += line.encode() + b'\r\n'
        return bytes(out)

    def power_cycle(self) -> None:
        """Model unplug/replug of a USB-powered tag: binary mode, streams off, buffers empty."""
        self.mode = 'binary'
        self.streams.clear()
        self._bin.clear()
        self._bin_since_s = None
        self._last_cr_s = None
        self._line.clear()

    # -- input --------------------------------------------------------------------------------

    def receive(self, data: bytes, now_s: float) -> bytes:
        """Take bytes written by the host; return the device's immediate answer.

        Parameters
        ----------
        data : bytes
            Bytes received.
        now_s : float
            Device time [s].

        Returns
        -------
        bytes
            Replies, echoes, prompts.
        """
        out = bytearray()
        data = bytes(data)
        while data:
            if self.mode == 'binary':
                data = self._binary(data, now_s, out)
            else:
                data = self._shell(data, now_s, out)
        return bytes(out)

    def _binary(self, data: bytes, now_s: float, out: bytearray) -> bytes:
        """Consume binary-mode input; return what is left for the shell (after entering it)."""
        if not self._bin:
            self._bin_since_s = now_s
        self._bin += data
        b = self._bin
        while b:
            first = b[0]
            if first == 0x0D:
                del b[0]
                if self._last_cr_s is not None and now_s - self._last_cr_s <= 1.0:
                    self._last_cr_s = None
                    self.mode = 'shell'
                    self._line.clear()
                    out += BANNER + PROMPT
                    rest = bytes(b)
                    b.clear()
                    self._bin_since_s = None
                    return rest
                self._last_cr_s = now_s
                continue
            if first in _REQUEST_LENGTH:
                if len(b) < 2 or len(b) < 2 + b[1]:
                    return b''  # wait for the rest (or the frame timeout)
                frame = bytes(b[:2 + b[1]])
                del b[:2 + b[1]]
                self._last_cr_s = None
                out += self._answer(frame)
                continue
            self._last_cr_s = None
            k = 1
            if 0x20 <= first <= 0x7E or first == 0x0A:
                while k < len(b) and (0x20 <= b[k] <= 0x7E or b[k] == 0x0A):
                    k += 1
            else:
                k = min(len(b), 2 + (b[1] if len(b) > 1 else 0))
            del b[:k]
            out += tlv.encode_error_reply(1)
        self._bin_since_s = None
        return b''

    def _answer(self, frame: bytes) -> bytes:
        cmd, length, value = frame[0], frame[1], frame[2:]
        if length != _REQUEST_LENGTH[cmd]:
            return tlv.encode_error_reply(3)
        epoch = self.latest
        position: DevicePosition | None = epoch.position if epoch is not None else None
        if cmd == tlv.CMD_POS_GET:
            return tlv.encode_pos_get_reply(position)
        if cmd == tlv.CMD_LOC_GET:
            ranges = epoch.ranges if epoch is not None else ()
            return tlv.encode_loc_get_reply(position, ranges)
        if cmd == tlv.CMD_UPD_RATE_GET:
            period = self._period_100ms
            return tlv.encode_upd_rate_get_reply(period, period)
        # dwm_upd_rate_set
        moving, _stationary = struct.unpack('<HH', value)
        if moving < 1:
            return tlv.encode_error_reply(3)
        self._base_s = self._next_epoch_s
        self._slot = 0
        self._period_s = moving / 10.0
        return tlv.encode_error_reply(0)

    def _shell(self, data: bytes, now_s: float, out: bytearray) -> bytes:
        for k, byte in enumerate(data):
            if byte == 0x0D:
                command = self._line.decode('ascii', errors='replace').strip()
                self._line.clear()
                out += b'\r\n'
                self._execute(command, now_s, out)
                if self.mode == 'binary':
                    return data[k + 1:]
            elif byte in (0x08, 0x7F):
                if self._line:
                    self._line.pop()
                    out += b'\x08 \x08'
            elif 0x20 <= byte <= 0x7E and len(self._line) < 80:
                self._line.append(byte)
                out.append(byte)
        return b''

    def _stamp(self, now_s: float) -> bytes:
        t = self._boot_s + now_s
        return f'[{int(t):06d}.{int((t % 1) * 1000):03d} INF]'.encode()

    def _execute(self, command: str, now_s: float, out: bytearray) -> None:
        if command in _STREAM_ORDER:
            self.streams ^= {command}
        elif command == 'quit':
            self.mode = 'binary'
            self._last_cr_s = None
            return
        elif command == 'si':
            period = self._period_100ms
            mode = 'tn (act,twr,np,le)' if self.role == 'tag' else 'tn (pasv,np,nole)'
            ts = self._stamp(now_s)
            for text in (
                    'sys: fw2 fw_ver=x01030001 cfg_ver=x00010700',
                    f'uwb0: panid=x0001 addr=x{self.address}',
                    f'mode: {mode}',
                    'uwbmac: connected',
                    f'cfg: sync=0 fwup=0 ble=0 leds=1 le=1 lp=0 stat_det=0 (sens=1) mode=0 '
                    f'upd_rate_norm={period} upd_rate_stat={period} label=DW{self.tag_id}'):
                out += ts + b' ' + text.encode() + b'\r\n'
        elif command == 'la':
            ts = self._stamp(now_s)
            anchors = self.simulator.anchors.anchors
            out += ts + f' AN: cnt={len(anchors)} seq=x{len(anchors):02x}'.encode() + b'\r\n'
            for k, a in enumerate(anchors):
                x, y, z = a.position_m
                out += ts + (f'     {k}) id=000000000000{a.id} seat={k} idl=0 seens=0 lqi=0 '
                             f'fl=5001 map=00000000 pos={x:.2f}:{y:.2f}:{z:.2f}').encode() + b'\r\n'
        elif command in ('help', '?'):
            out += _HELP
        elif command:
            out += b'Unknown command\r\n'
        out += PROMPT
