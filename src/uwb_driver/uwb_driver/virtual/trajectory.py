# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Trajectory input of the virtual DWM1001: the CSV written by ``boomerang-sim run``.

Header ``t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,qx,qy,qz,qw,wx_radps,wy_radps,wz_radps``; only
``t_s, x_m, y_m, z_m`` are used (other columns may be absent). ``t_s`` must be finite and
strictly increasing. Positions between samples are interpolated linearly. The same reader loads
the ``--flight`` CSV of ``uwb-coverage``.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import TrajectoryError

__all__ = ['AT_END_CHOICES', 'Trajectory', 'load_trajectory_csv', 'parse_trajectory_csv']

#: What to do after the last sample: start again, keep the last point, or end.
AT_END_CHOICES = ('loop', 'hold', 'exit')
_REQUIRED = ('t_s', 'x_m', 'y_m', 'z_m')
_NEED = ','.join(_REQUIRED)


@dataclass(frozen=True)
class Trajectory:
    """A sampled 3-D path.

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample times, shape (N,), strictly increasing [s].
    position_m : numpy.ndarray
        Positions, shape (N, 3) [m].
    """

    t_s: np.ndarray
    position_m: np.ndarray

    @property
    def duration_s(self) -> float:
        """Time from the first to the last sample [s]."""
        return float(self.t_s[-1] - self.t_s[0])

    def position_at(self, elapsed_s: float, at_end: str = 'hold') -> np.ndarray | None:
        """Position at ``elapsed_s`` after the first sample.

        Parameters
        ----------
        elapsed_s : float
            Time since the first sample [s] (negative values give the first point).
        at_end : str
            ``'loop'`` (wrap around), ``'hold'`` (last point) or ``'exit'`` (``None`` after the
            end).

        Returns
        -------
        numpy.ndarray or None
            ``(x, y, z)`` [m].
        """
        duration = self.duration_s
        if elapsed_s > duration:
            if at_end == 'exit':
                return None
            if at_end == 'loop' and duration > 0:
                elapsed_s = math.fmod(elapsed_s, duration)
            else:
                elapsed_s = duration
        t = self.t_s[0] + max(elapsed_s, 0.0)
        return np.array([np.interp(t, self.t_s, self.position_m[:, k]) for k in range(3)])


def parse_trajectory_csv(text: str, source: str = '<string>', *,
                         min_samples: int = 1) -> Trajectory:
    """Parse trajectory CSV text.

    Parameters
    ----------
    text : str
        CSV with a header containing at least ``t_s,x_m,y_m,z_m`` (other columns are ignored).
    source : str
        Name for error messages.
    min_samples : int
        Fewest sample rows accepted.

    Returns
    -------
    Trajectory
        The trajectory (times as in the file).

    Raises
    ------
    TrajectoryError
        On malformed CSV, a missing column, a row without the needed cells, a non-numeric or
        non-finite value, fewer than ``min_samples`` rows or ``t_s`` not strictly increasing
        (one line naming ``source`` and, for a row, its line).
    """
    reader = csv.reader(io.StringIO(text, newline=''))
    try:
        rows = _read_samples(reader, source)
    except csv.Error as exc:
        raise TrajectoryError(f'{source}:{reader.line_num}: malformed CSV: {exc}') from None
    if len(rows) < min_samples:
        raise TrajectoryError(f'{source}: needs at least {min_samples} sample row(s), '
                              f'got {len(rows)}')
    arr = np.asarray(rows, dtype=float)
    return Trajectory(arr[:, 0].copy(), arr[:, 1:4].copy())


def _read_samples(reader: Any, source: str) -> list[list[float]]:
    header = next(reader, None)
    if header is None:
        raise TrajectoryError(f'{source}: empty file (expected a header with {_NEED})')
    header = [h.strip() for h in header]
    missing = [c for c in _REQUIRED if c not in header]
    if missing:
        raise TrajectoryError(f'{source}: header lacks {",".join(missing)} (need {_NEED})')
    idx = [header.index(c) for c in _REQUIRED]
    rows: list[list[float]] = []
    for cells in reader:
        if not any(c.strip() for c in cells):
            continue
        where = f'{source}:{reader.line_num}'
        if len(cells) <= max(idx):
            raise TrajectoryError(f'{where}: {len(cells)} fields, the header has {len(header)}')
        values = []
        for name, i in zip(_REQUIRED, idx, strict=True):
            try:
                value = float(cells[i])
            except ValueError:
                raise TrajectoryError(
                    f'{where}: {name} {cells[i].strip()!r} is not a number') from None
            if not math.isfinite(value):
                raise TrajectoryError(f'{where}: {name} {value} is not finite')
            values.append(value)
        if rows and values[0] <= rows[-1][0]:
            raise TrajectoryError(f'{where}: t_s {values[0]!r} after {rows[-1][0]!r}: times '
                                  'must be strictly increasing')
        rows.append(values)
    return rows


def load_trajectory_csv(path: str | os.PathLike, *, min_samples: int = 1) -> Trajectory:
    """Load a trajectory CSV file (see :func:`parse_trajectory_csv`).

    This is the one reader of ``t_s,x_m,y_m,z_m`` CSV files: ``uwb-virtual-tag`` and
    ``uwb-coverage --flight`` both use it.

    Parameters
    ----------
    path : str or path-like
        File to read.
    min_samples : int
        Fewest sample rows accepted.

    Returns
    -------
    Trajectory
        The trajectory.

    Raises
    ------
    TrajectoryError
        When the file cannot be read, is not UTF-8 text or is invalid.
    """
    try:
        with open(path, encoding='utf-8', newline='') as fh:
            text = fh.read()
    except OSError as exc:
        raise TrajectoryError(f'{path}: cannot read trajectory: {exc.strerror or exc}') from None
    except UnicodeDecodeError:
        raise TrajectoryError(f'{path}: not UTF-8 text') from None
    return parse_trajectory_csv(text, str(path), min_samples=min_samples)
