# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Parsing of single PANS shell lines (``lec``, ``les``, ``lep``, listener ``lep``, ``si``, ``la``).

:func:`parse_shell_line` turns one already-split line into records and reject reasons; it never
raises on device output. Splitting a byte stream into lines is :class:`~.stream.StreamParser`'s
job.

Policy (where the firmware documentation is silent)
---------------------------------------------------
* Prompts (``dwm>``) are removed wherever they occur; text before the first ``DIST,`` / ``POS,`` /
  ``les`` anchor token (a command echo such as ``lec`` glued to the first line, or garbage) is
  dropped and counted as the stat ``echo_prefix``.
* Numbers in the stream must look like the firmware prints them: coordinates and ranges need a
  decimal point (``-?d+.d+``), quality factors are integers 0-100. A truncated token therefore
  never becomes a silent wrong number.
* A ``lec`` anchor group is 6 comma tokens ``ANk,<hex4>,x,y,z,range``. Malformed groups are
  skipped (``malformed_anchor_group``) and parsing resumes at the next ``AN``/``POS`` token; the
  remaining well-formed groups are kept. A ``0.00`` range is dropped (``zero_range``), as is any
  negative or non-finite one (``bad_range``); a repeated anchor within a line keeps the first
  (``duplicate_anchor``). A group count different from ``DIST,<n>`` adds
  ``anchor_count_mismatch``.
* A line without its ``DIST,`` header (the first line after connecting, read mid-line) is
  rejected as ``truncated_line``; text that is none of the known formats as
  ``unrecognised_line``. A data line that yields neither a range nor a position is rejected
  as ``empty_epoch``.
* ``POS`` with ``nan`` (PANS R2 without a fix) or an absent ``POS`` gives ``position=None``
  and the stat ``no_fix``; a garbled ``POS`` gives ``malformed_position``.
* Several ``DIST,`` (or lep ``POS,``) reports in one line — a lost line end — are parsed as
  separate reports (stat ``glued_lines``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from .records import (
    SOURCE_LEC,
    SOURCE_LEP,
    SOURCE_LES,
    SOURCE_LISTENER,
    AnchorRange,
    DevicePosition,
    EpochRecord,
)

__all__ = [
    'BANNER_PREFIX',
    'PROMPT',
    'SHELL_COMMANDS',
    'ShellLineResult',
    'classify_stream',
    'parse_shell_line',
    'strip_prompts',
]

#: The shell prompt (followed by one space).
PROMPT = 'dwm>'
#: First words of the banner printed when the shell is entered.
BANNER_PREFIX = 'DWM1001 TWR Real Time Location System'
#: Commands whose bare echo is ignored rather than counted as unrecognised.
SHELL_COMMANDS = frozenset({
    '?', 'help', 'quit', 'lec', 'les', 'lep', 'lea', 'si', 'la', 'lb', 'nmg', 'nmt', 'nmtl',
    'nma', 'nmi', 'nmp', 'nmo', 'nmb', 'reset', 'aurs', 'aurg', 'apg', 'aps', 'acas', 'acts',
    'av', 'ut', 'frst', 'tlv', 'twi', 'aid', 'scs', 'scg', 'gc', 'gg', 'gs', 'gt', 'f', 'stg',
    'stc', 'utpg', 'ups', 'upg', 'bpc', 'otpg',
})

_PROMPT_RE = re.compile(r'dwm>\s?')
_DEC_RE = re.compile(r'-?\d+\.\d+\Z')
_INT_RE = re.compile(r'\d{1,3}\Z')
_HEX4_RE = re.compile(r'[0-9A-Fa-f]{4}\Z')
_AN_RE = re.compile(r'AN\d{1,2}\Z')
_NAN_RE = re.compile(r'[-+]?(nan|inf)\Z', re.IGNORECASE)
_LES_ANCHOR_RE = re.compile(
    r'([0-9A-Fa-f]{4})\[(-?\d+\.\d+),(-?\d+\.\d+),(-?\d+\.\d+)\]=(-?\d+\.\d+|[-+]?nan)\Z',
    re.IGNORECASE)
_LES_ANCHOR_SEARCH = re.compile(r'[0-9A-Fa-f]{4}\[[^\]]*\]=\S*\Z')
_LES_HINT_RE = re.compile(r'[0-9A-Fa-f]{4}\[[^\]]*\]=|le_us=|est\[')
_LES_EST_RE = re.compile(r'est\[([^\]]*)\]\Z')
_LE_US_RE = re.compile(r'le_us=(\d+)\Z')
_INFO_RE = re.compile(r'\[\d+\.\d+ (INF|ERR|WRN|DBG)\]')
_FRAGMENT_RE = re.compile(r'(^|,)AN\d{1,2},[0-9A-Fa-f]{4},')
_BANNER_FIELD_RE = re.compile(r'(Copyright|License|Compiled|Help)\s*:')
_HEX_FLAGS_RE = re.compile(r'x[0-9A-Fa-f]{1,4}\Z')
_ADDR_RE = re.compile(r'addr=x([0-9A-Fa-f]{16})\b')
_LABEL_RE = re.compile(r'label=(\S+)')
_MODE_RE = re.compile(r'mode: (\w+)')
_RATE_RE = re.compile(r'upd_rate_norm=(\d+) upd_rate_stat=(\d+)')
_LA_RE = re.compile(
    r'\d+\) id=([0-9A-Fa-f]{4,16}) .*pos=(-?\d+(?:\.\d+)?):(-?\d+(?:\.\d+)?):(-?\d+(?:\.\d+)?)')


@dataclass
class ShellLineResult:
    """What :func:`parse_shell_line` made of one line.

    Attributes
    ----------
    kind : str
        ``'epoch'``, ``'info'``, ``'ignored'``, ``'rejected'`` or ``'empty'`` (nothing but
        prompts and white space).
    records : list of EpochRecord
        Parsed reports.
    reasons : list of str
        Reject reasons (one entry per occurrence).
    stats : list of str
        Informational counters (``no_fix``, ``echo_prefix``, ``glued_lines``, ...).
    info : dict
        ``si`` fields learned: keys among ``address``, ``tag_id``, ``label``, ``mode``,
        ``update_rate_moving_100ms``, ``update_rate_stationary_100ms``.
    anchors : dict
        Anchor positions reported (id -> (x, y, z) [m]): by ``la`` and by every well-formed
        ``lec``/``les`` anchor group, including those with a dropped 0.00 range.
    """

    kind: str
    records: list[EpochRecord] = field(default_factory=list)
    reasons: list[str] = field(default_factory=list)
    stats: list[str] = field(default_factory=list)
    info: dict = field(default_factory=dict)
    anchors: dict = field(default_factory=dict)


def strip_prompts(text: str) -> str:
    """Remove every ``dwm>`` prompt (and the space after it) from ``text``.

    Parameters
    ----------
    text : str
        A line.

    Returns
    -------
    str
        The line without prompts.
    """
    return _PROMPT_RE.sub('', text)


def classify_stream(text: str) -> str | None:
    """Tell which stream a (prompt-free) line belongs to, without validating it.

    Parameters
    ----------
    text : str
        One line.

    Returns
    -------
    str or None
        ``'lec'``, ``'les'``, ``'lep'`` (tag or listener), or ``None``.
    """
    if 'DIST,' in text:
        return SOURCE_LEC
    if _LES_HINT_RE.search(text):
        return SOURCE_LES
    if 'POS,' in text:
        return SOURCE_LEP
    return None


def _dec(token: str) -> float | None:
    if _DEC_RE.match(token):
        return float(token)
    return None


def _qf(token: str) -> int | None:
    if _INT_RE.match(token):
        value = int(token)
        if value <= 100:
            return value
    return None


def _position(tokens: list[str]) -> tuple[str, DevicePosition | None]:
    """Return ('ok'|'nofix'|'bad', position) for x, y, z, qf tokens."""
    if len(tokens) != 4:
        return 'bad', None
    if any(_NAN_RE.match(t) for t in tokens[:3]):
        return 'nofix', None
    xyz = [_dec(t) for t in tokens[:3]]
    qf = _qf(tokens[3])
    if any(v is None for v in xyz) or qf is None:
        return 'bad', None
    return 'ok', DevicePosition((xyz[0], xyz[1], xyz[2]), qf)


def _range_ok(range_m: float, reasons: list[str]) -> bool:
    if not math.isfinite(range_m) or range_m < 0.0:
        reasons.append('bad_range')
        return False
    if range_m == 0.0:
        reasons.append('zero_range')
        return False
    return True


def _parse_lec(segment: str, stamp_ns: int, tag_id: str | None, raw: str,
               out: ShellLineResult) -> EpochRecord | None:
    reasons: list[str] = []
    tokens = segment.split(',')
    # tokens[0] == 'DIST'
    declared = int(tokens[1]) if len(tokens) > 1 and tokens[1].isdigit() else None
    if declared is None:
        reasons.append('malformed_header')
    ranges: list[AnchorRange] = []
    seen: set[str] = set()
    position = None
    pos_state = 'absent'
    groups = 0
    i = 2 if declared is not None else 1
    n = len(tokens)
    while i < n:
        tok = tokens[i]
        if _AN_RE.match(tok):
            groups += 1
            group = tokens[i + 1:i + 6]
            ok = len(group) == 5 and _HEX4_RE.match(group[0]) is not None
            values = [_dec(t) for t in group[1:]] if ok else []
            if ok and all(v is not None for v in values):
                anchor_id = group[0].upper()
                xyz = (values[0], values[1], values[2])
                out.anchors.setdefault(anchor_id, xyz)
                if anchor_id in seen:
                    reasons.append('duplicate_anchor')
                elif _range_ok(values[3], reasons):
                    seen.add(anchor_id)
                    ranges.append(AnchorRange(anchor_id, xyz, values[3], None))
                i += 6
                continue
        elif tok == 'POS':
            pos_state, position = _position(tokens[i + 1:i + 5])
            if pos_state == 'bad':
                reasons.append('malformed_position')
            if i + 5 < n:
                reasons.append('trailing_garbage')
            break
        elif tok.strip() == '':
            i += 1
            continue
        # a malformed group or a stray token: resume at the next AN/POS token
        reasons.append('malformed_anchor_group')
        i += 1
        while i < n and not (_AN_RE.match(tokens[i]) or tokens[i] == 'POS'):
            i += 1
    if declared is not None and declared != groups:
        reasons.append('anchor_count_mismatch')
    out.reasons.extend(reasons)
    if pos_state in ('absent', 'nofix'):
        out.stats.append('no_fix')
    if not ranges and position is None:
        out.reasons.append('empty_epoch')
        return None
    return EpochRecord(stamp_ns, SOURCE_LEC, tag_id, tuple(ranges), position, raw,
                       warnings=tuple(reasons))


def _parse_les(text: str, stamp_ns: int, tag_id: str | None, raw: str,
               out: ShellLineResult) -> EpochRecord | None:
    reasons: list[str] = []
    ranges: list[AnchorRange] = []
    seen: set[str] = set()
    position = None
    le_us = None
    pos_state = 'absent'
    tokens = text.split()
    for k, tok in enumerate(tokens):
        m = _LES_ANCHOR_RE.match(tok)
        if m is None and k == 0:
            found = _LES_ANCHOR_SEARCH.search(tok)
            if found is not None and found.start() > 0:
                out.stats.append('echo_prefix')
                m = _LES_ANCHOR_RE.match(found.group(0))
        if m is not None:
            anchor_id = m.group(1).upper()
            range_m = float(m.group(5))
            xyz = (float(m.group(2)), float(m.group(3)), float(m.group(4)))
            out.anchors.setdefault(anchor_id, xyz)
            if anchor_id in seen:
                reasons.append('duplicate_anchor')
            elif _range_ok(range_m, reasons):
                seen.add(anchor_id)
                ranges.append(AnchorRange(anchor_id, xyz, range_m, None))
            continue
        m = _LE_US_RE.match(tok)
        if m is not None:
            le_us = int(m.group(1))
            continue
        m = _LES_EST_RE.match(tok)
        if m is not None:
            pos_state, position = _position(m.group(1).split(','))
            if pos_state == 'bad':
                reasons.append('malformed_position')
            continue
        reasons.append('malformed_anchor_group')
    out.reasons.extend(reasons)
    if pos_state in ('absent', 'nofix'):
        out.stats.append('no_fix')
    if not ranges and position is None:
        out.reasons.append('empty_epoch')
        return None
    return EpochRecord(stamp_ns, SOURCE_LES, tag_id, tuple(ranges), position, raw,
                       le_us=le_us, warnings=tuple(reasons))


def _parse_lep(segment: str, stamp_ns: int, tag_id: str | None, raw: str,
               out: ShellLineResult) -> EpochRecord | None:
    tokens = segment.split(',')[1:]
    listener_index = None
    if len(tokens) == 4:  # tag: POS,x,y,z,qf
        source = SOURCE_LEP
    elif (len(tokens) in (6, 7) and tokens[0].isdigit() and _HEX4_RE.match(tokens[1])
          and (len(tokens) == 6 or _HEX_FLAGS_RE.match(tokens[6]))):
        # listener: POS,index,tag,x,y,z,qf[,xHH]
        source = SOURCE_LISTENER
        listener_index = int(tokens[0])
        tag_id = tokens[1].upper()
        tokens = tokens[2:6]
    else:
        out.reasons.append('malformed_position')
        return None
    state, position = _position(tokens)
    if state == 'nofix':
        out.stats.append('no_fix')
        return None
    if state == 'bad':
        out.reasons.append('malformed_position')
        return None
    return EpochRecord(stamp_ns, source, tag_id, (), position, raw,
                       listener_index=listener_index)


def _parse_info(text: str, out: ShellLineResult) -> None:
    m = _ADDR_RE.search(text)
    if m is not None:
        address = m.group(1).upper()
        out.info['address'] = address
        out.info['tag_id'] = address[-4:]
    m = _LABEL_RE.search(text)
    if m is not None:
        out.info['label'] = m.group(1)
    m = _MODE_RE.search(text)
    if m is not None:
        out.info['mode'] = m.group(1)
    m = _RATE_RE.search(text)
    if m is not None:
        out.info['update_rate_moving_100ms'] = int(m.group(1))
        out.info['update_rate_stationary_100ms'] = int(m.group(2))
    m = _LA_RE.search(text)
    if m is not None:
        anchor_id = m.group(1).upper()[-4:]
        xyz = (float(m.group(2)), float(m.group(3)), float(m.group(4)))
        if all(math.isfinite(v) for v in xyz):
            out.anchors[anchor_id] = xyz


def _parse_reports(text: str, marker: str,
                   parse: Callable[..., EpochRecord | None], stamp_ns: int,
                   tag_id: str | None, raw: str, out: ShellLineResult) -> None:
    """Parse each ``marker`` report of ``text`` (which holds at least one) with ``parse``.

    Text before the first ``marker`` is dropped (stat ``echo_prefix``); more than one report
    means lost line ends (stat ``glued_lines``).
    """
    parts = text.split(marker)
    if parts[0]:
        out.stats.append('echo_prefix')
    if len(parts) > 2:
        out.stats.append('glued_lines')
    for part in parts[1:]:
        rec = parse(marker + part, stamp_ns, tag_id, raw, out)
        if rec is not None:
            out.records.append(rec)


def parse_shell_line(line: str, stamp_ns: int, tag_id: str | None = None) -> ShellLineResult:
    """Parse one shell line (without its line terminator).

    Parameters
    ----------
    line : str
        The line as received (prompts, echoes and U+FFFD replacement characters allowed).
    stamp_ns : int
        Arrival stamp to put on the records [ns].
    tag_id : str or None
        Tag id to put on tag records (the shell streams do not carry it).

    Returns
    -------
    ShellLineResult
        Never raises on any input string.
    """
    raw = line
    text = strip_prompts(line).strip()
    out = ShellLineResult(kind='empty')
    if not text:
        return out
    if '\ufffd' in text:
        out.stats.append('non_ascii')
    if 'DIST,' in text:
        _parse_reports(text, 'DIST,', _parse_lec, stamp_ns, tag_id, raw, out)
    elif _INFO_RE.search(text):
        out.kind = 'info'
        _parse_info(text, out)
        return out
    elif _LES_HINT_RE.search(text):
        rec = _parse_les(text, stamp_ns, tag_id, raw, out)
        if rec is not None:
            out.records.append(rec)
    elif _FRAGMENT_RE.search(text):
        out.reasons.append('truncated_line')
    elif 'POS,' in text:
        _parse_reports(text, 'POS,', _parse_lep, stamp_ns, tag_id, raw, out)
        if not out.records and not out.reasons:
            out.kind = 'ignored'  # a position report without a fix
            return out
    elif (text in SHELL_COMMANDS or text.split()[0] in SHELL_COMMANDS
          or text.startswith(BANNER_PREFIX) or _BANNER_FIELD_RE.match(text)):
        out.kind = 'ignored'
        return out
    else:
        out.reasons.append('unrecognised_line')
    out.kind = 'epoch' if out.records else 'rejected'
    return out
