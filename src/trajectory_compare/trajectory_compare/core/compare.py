# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Offline comparison (:func:`compare`) and its incremental form (:class:`OnlineComparator`).

Pipeline of :func:`compare`
---------------------------
1. Measured flight: release and end detected on the measured track
   (:mod:`~trajectory_compare.core.events`), or the release instant given by the user.
2. Predicted flight: the predicted track starts at release (the simulator's ``t_s = 0``, or the
   simulator node's re-timed path), so the time offset is
   ``offset = measured release - predicted first stamp`` unless given explicitly.
3. Alignment: ``none`` (default), ``time`` (offset search around step 2) or ``se3``
   (Umeyama on the matched samples after step 2, predicted mapped onto measured).
4. Association of the measured flight samples (release to end, inclusive) with the predicted
   track: interpolation (default) or one-to-one nearest stamps; only samples inside the
   predicted time span count for APE/RPE (as evo does): ``n_matched`` says how many.
5. Residuals, APE, RPE and the flight metrics of both tracks.

:class:`OnlineComparator` is what the comparator node drives: feed it measured samples one at a
time and a predicted track; it detects the release, returns a residual record per measured
sample of the flight, and, when the flight ends, the summary metrics computed by :func:`compare`
on exactly the samples it buffered — so node and command line agree by construction. Several
throws in one recording give one summary each.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from trajectory_compare.core.alignment import RigidTransform, search_time_offset, umeyama
from trajectory_compare.core.association import Matches, associate
from trajectory_compare.core.events import (
    EventConfig,
    Flight,
    ReleaseEvent,
    detect_end,
    detect_flights,
    detect_release,
    estimate_release_state,
    predicted_flight,
    require_flight,
)
from trajectory_compare.core.metrics import (
    FlightMetrics,
    Residuals,
    Statistics,
    ape,
    flight_metrics,
    rpe,
)
from trajectory_compare.core.track import Track
from trajectory_compare.errors import TrackError

__all__ = [
    'ALIGN_MODES',
    'REQUIRED_METRIC_KEYS',
    'CompareConfig',
    'Comparison',
    'OnlineComparator',
    'OnlineUpdate',
    'ResidualRecord',
    'compare',
    'measured_flight',
]

ALIGN_MODES = ('none', 'se3', 'time')
ASSOCIATIONS = ('interpolate', 'nearest')

#: Keys that ``metrics.json`` always has (the command-line contract).
REQUIRED_METRIC_KEYS = ('ape_rmse_m', 'ape_mean_m', 'ape_median_m', 'ape_max_m', 'n_matched',
                        'time_offset_s', 'max_range_measured_m', 'max_range_predicted_m',
                        'flight_time_measured_s', 'flight_time_predicted_s')


@dataclass(frozen=True)
class CompareConfig:
    """Settings of a comparison.

    Attributes
    ----------
    align : {'none', 'se3', 'time'}
    association : {'interpolate', 'nearest'}
    max_diff_s : float
        Stamp tolerance of the nearest association (s).
    rpe_delta_s : float
        Time delta of the RPE (s).
    time_search_s, time_step_s : float
        Half width and grid step of the ``time`` alignment search (s).
    release_time_s : float or None
        Release instant in the measured time base; None detects it.
    time_offset_s : float or None
        ``t_measured - t_predicted``; None derives it from the release (step 2 above).
    min_matched : int
        Fewest matched samples accepted.
    flight_index : int
        Which detected flight of a recording with several throws to compare (0 = first);
        ignored when ``release_time_s`` is given.
    events : EventConfig
        Release/landing detection thresholds.
    """

    align: str = 'none'
    association: str = 'interpolate'
    max_diff_s: float = 0.01
    rpe_delta_s: float = 0.5
    time_search_s: float = 1.0
    time_step_s: float = 0.005
    release_time_s: float | None = None
    time_offset_s: float | None = None
    min_matched: int = 3
    flight_index: int = 0
    events: EventConfig = field(default_factory=EventConfig)

    def __post_init__(self) -> None:
        if self.align not in ALIGN_MODES:
            raise TrackError(f'align must be one of {", ".join(ALIGN_MODES)}, got {self.align!r}')
        if self.association not in ASSOCIATIONS:
            raise TrackError(f'association must be one of {", ".join(ASSOCIATIONS)}, '
                             f'got {self.association!r}')
        for key in ('max_diff_s', 'rpe_delta_s', 'time_search_s', 'time_step_s'):
            value = getattr(self, key)
            if not np.isfinite(value) or value <= 0:
                raise TrackError(f'{key} must be positive, got {value!r}')
        for key in ('release_time_s', 'time_offset_s'):
            value = getattr(self, key)
            if value is not None and not np.isfinite(value):
                raise TrackError(f'{key} must be finite, got {value!r}')
        if self.flight_index < 0:
            raise TrackError('flight_index must be >= 0')
        if self.min_matched < 1:
            raise TrackError('min_matched must be at least 1')


def measured_flight(measured: Track, config: CompareConfig | None = None) -> Flight:
    """The flight to compare: detected, or starting at ``config.release_time_s``."""
    cfg = config or CompareConfig()
    ev = cfg.events
    if cfg.release_time_s is None:
        if cfg.flight_index == 0:
            return require_flight(measured, ev)
        flights = detect_flights(measured, ev)
        if cfg.flight_index >= len(flights):
            raise TrackError(f'{measured.name} track has {len(flights)} flight(s); flight '
                             f'{cfg.flight_index + 1} requested')
        return flights[cfg.flight_index]
    t_rel = float(cfg.release_time_s)
    if not (measured.start_s <= t_rel < measured.end_s):
        raise TrackError(f'release time {t_rel:.3f} s is outside the measured track '
                         f'[{measured.start_s:.3f}, {measured.end_s:.3f}] s')
    pos, vel = estimate_release_state(measured, t_rel, ev.release_fit_s)
    idx = int(np.searchsorted(measured.stamps_s, t_rel))
    rel = ReleaseEvent(t_rel, min(idx, len(measured) - 1), pos, vel)
    flight = detect_end(measured, rel, ev)
    if flight is None:
        last = len(measured) - 1
        flight = Flight(rel, measured.end_s, 'track_end', measured.positions_m[last].copy(), last)
    return flight


@dataclass(frozen=True, eq=False)
class Comparison:
    """Result of :func:`compare`.

    Attributes
    ----------
    config : CompareConfig
    measured : Track
        The whole measured track.
    measured_flight_track : Track
        Measured samples from release to end (what is compared and fitted).
    predicted : Track
        The predicted track in the measured time base, aligned (what ``predicted.tum`` holds).
    flight_measured, flight_predicted : Flight
    time_offset_s : float
        ``t_measured - t_predicted`` (s).
    transform : RigidTransform or None
        SE(3) alignment (predicted -> measured) when ``align = 'se3'``.
    matches : Matches
    residuals : Residuals
    ape, rpe : Statistics
    metrics_measured, metrics_predicted : FlightMetrics
    """

    config: CompareConfig
    measured: Track
    measured_flight_track: Track
    predicted: Track
    flight_measured: Flight
    flight_predicted: Flight
    time_offset_s: float
    transform: RigidTransform | None
    matches: Matches
    residuals: Residuals
    ape: Statistics
    rpe: Statistics
    metrics_measured: FlightMetrics
    metrics_predicted: FlightMetrics

    def metrics(self) -> dict:
        """The ``metrics.json`` content (JSON-ready; NaN stays NaN, the writer maps it to null)."""
        fm, fp = self.metrics_measured, self.metrics_predicted
        out: dict = {}
        out.update(self.ape.as_dict('ape'))
        out['n_matched'] = len(self.matches)
        out['n_measured_flight'] = len(self.measured_flight_track)
        out['n_predicted'] = len(self.predicted)
        out['time_offset_s'] = float(self.time_offset_s)
        out['align'] = self.config.align
        out['association'] = self.config.association
        out['alignment'] = None if self.transform is None else self.transform.as_dict()
        out['rpe_delta_s'] = float(self.config.rpe_delta_s)
        out.update(self.rpe.as_dict('rpe'))
        stats = self.residuals.statistics()
        for key in ('x', 'y', 'z', 'along_track', 'cross_track', 'vertical'):
            out[f'{key}_rmse_m'] = stats[key].rmse
            out[f'{key}_max_m'] = stats[key].max
        for tag, f in (('measured', fm), ('predicted', fp)):
            out[f'release_time_{tag}_s'] = f.release_stamp_s
            out[f'flight_time_{tag}_s'] = f.flight_time_s
            out[f'end_type_{tag}'] = f.end_type
            out[f'launch_point_{tag}_m'] = list(f.launch_point_m)
            out[f'landing_point_{tag}_m'] = list(f.landing_point_m)
            out[f'max_range_{tag}_m'] = f.max_range_m
            out[f'max_range_time_{tag}_s'] = f.max_range_time_s
            out[f'max_height_{tag}_m'] = f.max_height_m
            out[f'return_distance_{tag}_m'] = f.return_distance_m
        lm = np.asarray(fm.landing_point_m)
        lp = np.asarray(fp.landing_point_m)
        out['landing_error_m'] = float(np.linalg.norm(lm - lp))
        out['landing_error_horizontal_m'] = float(np.hypot(*(lm[:2] - lp[:2])))
        out['max_range_error_m'] = fm.max_range_m - fp.max_range_m
        out['flight_time_error_s'] = fm.flight_time_s - fp.flight_time_s
        rel = self.flight_measured.release
        out['release_position_m'] = rel.position_m.tolist()
        out['release_velocity_mps'] = rel.velocity_mps.tolist()
        out['release_speed_mps'] = rel.speed_mps
        out['release_heading_deg'] = rel.heading_deg
        out['release_elevation_deg'] = rel.elevation_deg
        return out


def compare(measured: Track, predicted: Track, config: CompareConfig | None = None) -> Comparison:
    """Compare a measured flight with a predicted trajectory.

    Parameters
    ----------
    measured : Track
        Measured track (any time base, e.g. ROS stamps in s).
    predicted : Track
        Predicted track, its first sample at release (its own time base).
    config : CompareConfig, optional

    Returns
    -------
    Comparison

    Raises
    ------
    TrackError
        Too short or flightless measured track, no overlap, too few matches.
    """
    cfg = config or CompareConfig()
    measured.require_samples(2)
    predicted.require_samples(2)
    flight_m = measured_flight(measured, cfg)
    flight_track = flight_m.samples(measured)
    if len(flight_track) < cfg.min_matched:
        raise TrackError(f'{measured.name} flight is too short: {len(flight_track)} sample(s) '
                         f'between release and end, need at least {cfg.min_matched}')
    if cfg.time_offset_s is not None:
        offset = float(cfg.time_offset_s)
    else:
        offset = flight_m.release.time_s - predicted.start_s
    if cfg.align == 'time':
        offset = search_time_offset(flight_track, predicted, offset, cfg.time_search_s,
                                    cfg.time_step_s)
    pred = predicted.shifted(offset)
    matches = associate(flight_track, pred, cfg.association, cfg.max_diff_s)
    transform = None
    if cfg.align == 'se3':
        transform = umeyama(matches.predicted_m, matches.measured_m)
        pred = pred.transformed(transform.rotation, transform.translation_m)
        matches = associate(flight_track, pred, cfg.association, cfg.max_diff_s)
    if len(matches) < cfg.min_matched:
        raise TrackError(f'only {len(matches)} measured sample(s) overlap the predicted track, '
                         f'need at least {cfg.min_matched}')
    flight_p = predicted_flight(pred, cfg.events)
    residuals = Residuals.from_matches(matches)
    return Comparison(cfg, measured, flight_track, pred, flight_m, flight_p, offset, transform,
                      matches, residuals, ape(matches), rpe(matches, cfg.rpe_delta_s),
                      flight_metrics(measured, flight_m), flight_metrics(pred, flight_p))


# ----------------------------------------------------------------------------- online
@dataclass(frozen=True)
class ResidualRecord:
    """Residual of one measured sample against the prediction (for ``/compare/residual``).

    Attributes
    ----------
    stamp_s : float
        Measured stamp (s).
    time_since_release_s : float
    measured_m, predicted_m, error_m : tuple of 3 floats
        Positions and ``measured - predicted`` (m), map frame.
    error_norm_m, along_track_m, cross_track_m, vertical_m : float
    """

    stamp_s: float
    time_since_release_s: float
    measured_m: tuple[float, float, float]
    predicted_m: tuple[float, float, float]
    error_m: tuple[float, float, float]
    error_norm_m: float
    along_track_m: float
    cross_track_m: float
    vertical_m: float


@dataclass(frozen=True)
class OnlineUpdate:
    """What one call of :class:`OnlineComparator` produced.

    Attributes
    ----------
    residuals : tuple of ResidualRecord
        New residual records (possibly several: samples buffered before the release was
        confirmed are released at once).
    summaries : tuple of dict
        Metrics of flights that ended (same content as :meth:`Comparison.metrics`, plus
        ``flight_index``).
    events : tuple of str
        ``"release"``, ``"end"``, ``"error: <message>"``.
    """

    residuals: tuple = ()
    summaries: tuple = ()
    events: tuple = ()


class OnlineComparator:
    """Incremental comparison of a measured stream with a predicted track.

    Parameters
    ----------
    config : CompareConfig, optional
        Used for the summary of each flight; per-sample residual records use the release-based
        time offset and no spatial alignment (``se3`` and ``time`` need the whole flight).
    idle_buffer_s : float
        While waiting for a release only the last ``idle_buffer_s`` seconds are kept.

    Notes
    -----
    ``release_time_s`` and ``time_offset_s`` of ``config`` are ignored (each flight is
    detected). Not thread-safe: the node calls it from one callback group.
    """

    def __init__(self, config: CompareConfig | None = None, idle_buffer_s: float = 10.0) -> None:
        cfg = config or CompareConfig()
        # each flight is detected: no given release time, offset or flight index
        self.config = replace(cfg, release_time_s=None, time_offset_s=None, flight_index=0)
        self.idle_buffer_s = float(idle_buffer_s)
        self._predicted: Track | None = None
        self._t: list[float] = []
        self._p: list[np.ndarray] = []
        self._v: list[np.ndarray | None] = []
        self._c: list[np.ndarray | None] = []
        self._release: ReleaseEvent | None = None
        self._emitted_until = -np.inf
        self.flight_count = 0

    # -------------------------------------------------------------- inputs
    def set_predicted(self, track: Track) -> None:
        """Set or replace the predicted track (its first sample = release)."""
        self._predicted = track

    @property
    def in_flight(self) -> bool:
        """True between a confirmed release and the end of that flight."""
        return self._release is not None

    def add_measured(self, stamp_s: float, position_m, velocity_mps=None,
                     covariance_m2=None) -> OnlineUpdate:
        """Feed one measured sample (stamps must increase; older ones are ignored).

        Parameters
        ----------
        stamp_s : float
        position_m : array_like, shape (3,)
        velocity_mps : array_like, shape (3,), optional
            All samples of a stream must either have or lack it.
        covariance_m2 : array_like, shape (3, 3), optional
        """
        stamp = float(stamp_s)
        pos = np.asarray(position_m, float).reshape(3)
        if not np.isfinite(stamp) or not np.all(np.isfinite(pos)):
            return OnlineUpdate(events=('error: non-finite measured sample ignored',))
        if self._t and stamp <= self._t[-1]:
            return OnlineUpdate(events=('error: measured stamp not increasing; sample ignored',))
        self._t.append(stamp)
        self._p.append(pos)
        self._v.append(None if velocity_mps is None else np.asarray(velocity_mps, float))
        self._c.append(None if covariance_m2 is None else np.asarray(covariance_m2, float))
        return self._step()

    def finish(self) -> OnlineUpdate:
        """End of the stream: close an open flight (end type ``track_end``)."""
        if self._release is None or self._predicted is None:
            return OnlineUpdate()
        track = self._buffer_track()
        summary = self._summarise(track)
        self._reset(len(self._t))
        return OnlineUpdate(summaries=(summary,), events=('end',))

    # -------------------------------------------------------------- internals
    def _buffer_track(self) -> Track:
        vel = None if any(v is None for v in self._v) else np.array(self._v)
        cov = None if any(c is None for c in self._c) else np.array(self._c)
        return Track(np.array(self._t), np.array(self._p), vel, cov, name='measured')

    def _trim_idle(self) -> None:
        if not self._t:
            return
        keep_from = int(np.searchsorted(np.array(self._t), self._t[-1] - self.idle_buffer_s))
        if keep_from > 0:
            self._reset(keep_from, keep_release=True)

    def _reset(self, start: int, keep_release: bool = False) -> None:
        self._t = self._t[start:]
        self._p = self._p[start:]
        self._v = self._v[start:]
        self._c = self._c[start:]
        if not keep_release:
            self._release = None

    def _records(self, track: Track, since_s: float,
                 until_s: float = np.inf) -> list[ResidualRecord]:
        rel = self._release
        pred = self._predicted.shifted(rel.time_s - self._predicted.start_s)
        t = track.stamps_s
        sel = np.flatnonzero((t >= max(rel.time_s, since_s)) & (t <= until_s)
                             & (t > self._emitted_until)
                             & (t >= pred.start_s) & (t <= pred.end_s))
        if sel.size == 0:
            return []
        ppos, pvel = pred.interpolate(t[sel])
        m = Matches(t[sel], sel, None, track.positions_m[sel], ppos, pvel)
        r = Residuals.from_matches(m)
        self._emitted_until = float(t[sel[-1]])
        return [ResidualRecord(float(r.stamps_s[k]), float(r.stamps_s[k] - rel.time_s),
                               tuple(float(x) for x in m.measured_m[k]),
                               tuple(float(x) for x in m.predicted_m[k]),
                               tuple(float(x) for x in r.error_map_m[k]),
                               float(r.error_norm_m[k]), float(r.along_track_m[k]),
                               float(r.cross_track_m[k]), float(r.vertical_m[k]))
                for k in range(sel.size)]

    def _summarise(self, track: Track) -> dict:
        self.flight_count += 1
        try:
            metrics = compare(track, self._predicted, self.config).metrics()
        except TrackError as exc:
            metrics = {'error': str(exc)}
        metrics['flight_index'] = self.flight_count
        return metrics

    def _step(self) -> OnlineUpdate:
        cfg = self.config.events
        if len(self._t) < 2 * cfg.kink_samples + 1:
            return OnlineUpdate()
        track = self._buffer_track()
        events: list[str] = []
        records: list[ResidualRecord] = []
        if self._release is None:
            rel = detect_release(track, cfg)
            if rel is None:
                self._trim_idle()
                return OnlineUpdate()
            self._release = rel
            self._emitted_until = -np.inf
            events.append('release')
        flight = detect_end(track, self._release, cfg)
        if self._predicted is not None:
            until = np.inf if flight is None else flight.end_time_s
            records = self._records(track, self._release.time_s, until)
        summaries: list[dict] = []
        if flight is not None:
            events.append('end')
            if self._predicted is not None:
                summaries.append(self._summarise(track))
            # next flight: drop the samples of this one and of the deceleration after it
            s = track.speeds_mps()
            start = flight.end_index + 1
            while start < len(track) and s[start] >= cfg.stop_speed_mps:
                start += 1
            self._reset(start)
        return OnlineUpdate(tuple(records), tuple(summaries), tuple(events))
