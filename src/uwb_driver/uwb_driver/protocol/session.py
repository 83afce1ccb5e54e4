# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Mode handling of a DWM1001 link as a pure state machine (no I/O, no clock).

:class:`ShellSession` decides which bytes to write. The caller feeds it what was read
(:meth:`ShellSession.on_receive`), calls :meth:`ShellSession.on_tick` regularly (every
50-100 ms is plenty) and writes whatever bytes these return, each return value in one write.
Times are the caller's monotonic clock in ns.

Shell targets (``'lec'``, ``'les'``, ``'lep'``; a listener uses ``'lep'`` too):

1. write ``CR CR`` (enters the shell from binary mode; in the shell it just prints prompts),
   repeated every ``enter_timeout_s`` until a ``dwm>`` prompt or a stream line arrives (a
   sleeping tag swallows the first byte; the retry covers it);
2. wait ``settle_s`` and watch which streams are already running (a stream left on before
   ``quit`` resumes on re-entry);
3. toggle off every other stream seen, toggle the target on unless it is already seen, one
   command per ``command_gap_s``;
4. ``STREAMING`` once a target line arrives. The commands *toggle*, and a tag at its stationary
   rate (default 10 s) may look silent although its stream is on: if no target line arrives
   within ``stream_timeout_s`` (default 12 s, longer than the default stationary period) the
   command is sent again; if a running stream goes silent that long the session starts over
   at step 1 (device reset or left the shell).

Binary target (``'binary'``): probe with ``dwm_loc_get``; a ``40 01`` status reply means binary
mode; text or no reply means the shell, so ``quit`` is written and the probe repeated. Once
``BINARY_READY`` the session writes ``dwm_loc_get`` at ``poll_rate_hz`` and sets
:attr:`ShellSession.expected_reply` (pass it to ``TlvStreamParser.expect``); no reply for
``reply_timeout_s`` goes back to probing.

:meth:`ShellSession.stop` returns the bytes that leave cleanly: the target toggled off (so it
does not resume on the next entry) and ``quit`` (back to binary mode, the power-on mode).
"""

from __future__ import annotations

import enum
import re

from . import tlv
from .shell import BANNER_PREFIX, classify_stream, strip_prompts

__all__ = ['DeviceMode', 'SessionState', 'ShellSession', 'detect_mode']

SHELL_TARGETS = ('lec', 'les', 'lep')
_STATUS_RE = re.compile(rb'\x40\x01[\x00-\x05]')
_EOL = re.compile(rb'[\r\n]+')
_BANNER = BANNER_PREFIX.encode()


def _has_prompt(data: bytes) -> bool:
    return b'dwm>' in data or _BANNER in data


class DeviceMode(str, enum.Enum):
    """What the device is believed to be in."""

    UNKNOWN = 'unknown'
    BINARY = 'binary'
    SHELL = 'shell'


class SessionState(str, enum.Enum):
    """States of :class:`ShellSession`."""

    IDLE = 'idle'
    ENTERING_SHELL = 'entering_shell'
    SETTLING = 'settling'
    STARTING_STREAM = 'starting_stream'
    STREAMING = 'streaming'
    PROBING_BINARY = 'probing_binary'
    LEAVING_SHELL = 'leaving_shell'
    BINARY_READY = 'binary_ready'
    CLOSED = 'closed'


def detect_mode(data: bytes) -> DeviceMode:
    """Guess the device mode from bytes it sent.

    Parameters
    ----------
    data : bytes
        Bytes read after writing something (e.g. a single CR or a TLV request).

    Returns
    -------
    DeviceMode
        ``SHELL`` for a prompt, banner or stream line; ``BINARY`` for a ``40 01 <err>`` status
        (the reply binary mode gives to text is ``40 01 01``); else ``UNKNOWN``.
    """
    if _has_prompt(data):
        return DeviceMode.SHELL
    text = data.decode('ascii', errors='replace')
    if any(classify_stream(line) for line in text.splitlines()):
        return DeviceMode.SHELL
    if _STATUS_RE.search(data):
        return DeviceMode.BINARY
    return DeviceMode.UNKNOWN


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


class ShellSession:
    """Bring a DWM1001 into the wanted mode and keep it there.

    Parameters
    ----------
    target : str
        ``'lec'``, ``'les'``, ``'lep'`` or ``'binary'``.
    enter_timeout_s : float
        Retry period of ``CR CR`` while no prompt arrives.
    settle_s : float
        Time to watch for already-running streams after the prompt.
    command_gap_s : float
        Minimum time between two shell commands.
    stream_timeout_s : float
        Silence of the target stream after which the toggle is re-sent / the session restarts.
    poll_rate_hz : float
        ``dwm_loc_get`` rate in binary mode.
    reply_timeout_s : float
        Binary mode: silence after which the mode is probed again.

    Attributes
    ----------
    state : SessionState
    mode : DeviceMode
    streams_on : set of str
        Streams believed to be running.
    attempts : int
        Number of (re)tries so far (entering, toggling, probing).
    expected_reply : int or None
        Command of the last TLV request written (``tlv.CMD_LOC_GET``), for the TLV parser.
    """

    def __init__(self, target: str = 'lec', *, enter_timeout_s: float = 1.5,
                 settle_s: float = 0.3, command_gap_s: float = 0.2,
                 stream_timeout_s: float = 12.0, poll_rate_hz: float = 10.0,
                 reply_timeout_s: float = 1.0) -> None:
        if target not in (*SHELL_TARGETS, 'binary'):
            raise ValueError(f'unknown target {target!r}; use lec, les, lep or binary')
        if poll_rate_hz <= 0:
            raise ValueError('poll_rate_hz must be > 0')
        self.target = target
        self._enter_ns = _ns(enter_timeout_s)
        self._settle_ns = _ns(settle_s)
        self._gap_ns = _ns(command_gap_s)
        self._stream_timeout_ns = _ns(stream_timeout_s)
        self._poll_ns = _ns(1.0 / poll_rate_hz)
        self._reply_timeout_ns = _ns(reply_timeout_s)
        self.state = SessionState.IDLE
        self.mode = DeviceMode.UNKNOWN
        self.streams_on: set[str] = set()
        self.attempts = 0
        self.expected_reply: int | None = None
        self._deadline_ns = 0
        self._queue: list[bytes] = []
        self._next_write_ns = 0
        self._last_target_ns: int | None = None
        self._last_reply_ns: int | None = None
        self._line_buf = b''

    @property
    def streaming(self) -> bool:
        """True once the target stream delivers (or binary polling gets replies)."""
        return self.state in (SessionState.STREAMING, SessionState.BINARY_READY)

    # -- public API ---------------------------------------------------------------------------

    def start(self, now_ns: int) -> bytes:
        """Begin (or restart after a reconnect); return the bytes to write.

        Parameters
        ----------
        now_ns : int
            Monotonic time [ns].

        Returns
        -------
        bytes
            What to write now.
        """
        self.mode = DeviceMode.UNKNOWN
        self._queue.clear()
        self._line_buf = b''
        self._last_target_ns = None
        self._last_reply_ns = None
        self.expected_reply = None
        if self.target == 'binary':
            return self._probe(now_ns)
        return self._enter(now_ns)

    def on_receive(self, data: bytes, now_ns: int) -> bytes:
        """Take bytes read from the device; return the bytes to write.

        Parameters
        ----------
        data : bytes
            Bytes read.
        now_ns : int
            Monotonic time [ns].

        Returns
        -------
        bytes
            What to write now (often empty).
        """
        if self.state in (SessionState.IDLE, SessionState.CLOSED) or not data:
            return b''
        prompt = _has_prompt(data)
        if _STATUS_RE.search(data) and self.target == 'binary':
            self.mode = DeviceMode.BINARY
            self._last_reply_ns = now_ns
            if self.state == SessionState.PROBING_BINARY:
                self.state = SessionState.BINARY_READY
                self._deadline_ns = now_ns
        seen = self._scan_lines(data, now_ns)
        shell = prompt or bool(seen)
        if shell:
            self.mode = DeviceMode.SHELL
        if self.target == 'binary':
            if shell and self.state in (SessionState.PROBING_BINARY, SessionState.BINARY_READY):
                return self._leave(now_ns)
            return b''
        if self.state == SessionState.ENTERING_SHELL and shell:
            self.state = SessionState.SETTLING
            self._deadline_ns = now_ns + self._settle_ns
        if self.state == SessionState.STARTING_STREAM and self.target in seen:
            self.state = SessionState.STREAMING
        return self._drain(now_ns)

    def on_tick(self, now_ns: int) -> bytes:
        """Advance timers; return the bytes to write.

        Parameters
        ----------
        now_ns : int
            Monotonic time [ns].

        Returns
        -------
        bytes
            What to write now (often empty).
        """
        st = self.state
        due = now_ns >= self._deadline_ns
        if st == SessionState.ENTERING_SHELL and due:
            return self._enter(now_ns)
        if st == SessionState.SETTLING and due:
            for other in sorted(self.streams_on - {self.target}):
                self._queue.append(other.encode() + b'\r')
                self.streams_on.discard(other)
            if self.target in self.streams_on:
                self.state = SessionState.STREAMING
            else:
                self._toggle_target(now_ns)
        elif st == SessionState.STARTING_STREAM and due:
            self._toggle_target(now_ns)
        elif st == SessionState.STREAMING:
            last = self._last_target_ns
            if last is None or now_ns - last >= self._stream_timeout_ns:
                self.streams_on.discard(self.target)
                return self._enter(now_ns)
        elif st == SessionState.PROBING_BINARY and due:
            return self._leave(now_ns)
        elif st == SessionState.LEAVING_SHELL and due:
            return self._probe(now_ns)
        elif st == SessionState.BINARY_READY:
            last = self._last_reply_ns
            if last is not None and now_ns - last >= self._reply_timeout_ns:
                return self._probe(now_ns)
            if due:
                self._deadline_ns = max(self._deadline_ns + self._poll_ns, now_ns)
                self.expected_reply = tlv.CMD_LOC_GET
                return tlv.request_loc_get()
        return self._drain(now_ns)

    def stop(self, now_ns: int) -> bytes:
        """Leave cleanly; return the bytes to write (then close the port).

        Parameters
        ----------
        now_ns : int
            Monotonic time [ns].

        Returns
        -------
        bytes
            Toggle-offs for the streams believed on, then ``quit``; empty in binary mode.
        """
        out = b''
        if self.mode == DeviceMode.SHELL or self.state in (
                SessionState.SETTLING, SessionState.STARTING_STREAM, SessionState.STREAMING):
            for name in sorted(self.streams_on):
                out += name.encode() + b'\r'
            out += b'quit\r'
        self.streams_on.clear()
        self._queue.clear()
        self.state = SessionState.CLOSED
        self.mode = DeviceMode.BINARY if out else self.mode
        return out

    # -- internals ----------------------------------------------------------------------------

    def _enter(self, now_ns: int) -> bytes:
        self.attempts += 1
        self.state = SessionState.ENTERING_SHELL
        self._deadline_ns = now_ns + self._enter_ns
        self._next_write_ns = now_ns + self._gap_ns
        return b'\r\r'

    def _probe(self, now_ns: int) -> bytes:
        self.attempts += 1
        self.state = SessionState.PROBING_BINARY
        self._deadline_ns = now_ns + self._reply_timeout_ns
        self._last_reply_ns = None
        self.expected_reply = tlv.CMD_LOC_GET
        return tlv.request_loc_get()

    def _leave(self, now_ns: int) -> bytes:
        self.attempts += 1
        self.state = SessionState.LEAVING_SHELL
        self._deadline_ns = now_ns + self._settle_ns + self._gap_ns
        self.expected_reply = None
        return b'quit\r'

    def _toggle_target(self, now_ns: int) -> None:
        self.attempts += 1
        self._queue.append(self.target.encode() + b'\r')
        self.streams_on.add(self.target)
        self.state = SessionState.STARTING_STREAM
        self._deadline_ns = now_ns + self._stream_timeout_ns

    def _drain(self, now_ns: int) -> bytes:
        if self._queue and now_ns >= self._next_write_ns:
            self._next_write_ns = now_ns + self._gap_ns
            return self._queue.pop(0)
        return b''

    def _scan_lines(self, data: bytes, now_ns: int) -> set[str]:
        buf = self._line_buf + data
        parts = _EOL.split(buf)
        self._line_buf = parts.pop()[-512:]
        seen: set[str] = set()
        for part in parts:
            kind = classify_stream(strip_prompts(part.decode('ascii', errors='replace')))
            if kind is not None:
                seen.add(kind)
        if self.target in seen:
            self._last_target_ns = now_ns
        self.streams_on |= seen
        return seen
