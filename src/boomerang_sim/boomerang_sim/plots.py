# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Matplotlib figures (Agg backend, written to PNG files).

* :func:`plot_flight`: the figures a thrower looks at -- XY path (paper 1 Fig 15), X and Y vs
  time (Fig 14), speed (Fig 16), precession and nutation (Fig 17), spin rate (Fig 18).
* :func:`plot_coefficients`: the averaged coefficients against chi (paper 1 Figs 3-6,
  extended to chi >= 1).
* :func:`plot_sweep`: inertia vs joint angle (paper 2 Fig 8) and XY paths (Fig 10).
* :func:`plot_montecarlo`: landing scatter.

Nutation is plotted as the angle between the spin axis and the vertical (paper 1's theta);
precession as paper 2's phi (azimuth of the spin axis), unwrapped.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt
import numpy as np

from boomerang_sim.errors import ConfigError

__all__ = ['plot_coefficients', 'plot_flight', 'plot_montecarlo', 'plot_sweep']


def _save(fig, path: str | os.PathLike) -> None:
    try:
        fig.savefig(path, dpi=110)
    except OSError as exc:
        raise ConfigError(f'{path}: cannot write: {exc.strerror or exc}') from None
    finally:
        plt.close(fig)


def _time_panel(a, t: np.ndarray, ylabel: str, title: str,
                curves: np.ndarray | dict[str, np.ndarray]) -> None:
    """Plot one curve, or labelled curves (label -> values) with a legend, against time ``t``."""
    if isinstance(curves, dict):
        for label, values in curves.items():
            a.plot(t, values, label=label)
        a.legend()
    else:
        a.plot(t, curves)
    a.set_xlabel('t (s)')
    a.set_ylabel(ylabel)
    a.set_title(title)


def plot_flight(trajectory, path: str | os.PathLike, title: str | None = None) -> None:
    """Six-panel figure of one flight."""
    tr = trajectory
    t = tr.t_s
    phi, theta, _ = tr.euler_angles_rad()
    nutation_deg = 90.0 - np.degrees(theta)
    fig, ax = plt.subplots(2, 3, figsize=(15, 8.5))
    a = ax[0, 0]
    a.plot(tr.position_m[:, 0], tr.position_m[:, 1])
    a.plot(tr.position_m[0, 0], tr.position_m[0, 1], 'go', label='release')
    a.plot(tr.position_m[-1, 0], tr.position_m[-1, 1], 'rx', label=tr.termination)
    a.set_xlabel('x (m)')
    a.set_ylabel('y (m)')
    a.set_aspect('equal', adjustable='datalim')
    a.set_title('Path (top view)')
    a.legend()
    _time_panel(ax[0, 1], t, 'position (m)', 'Position vs time',
                {axis: tr.position_m[:, k] for k, axis in enumerate('xyz')})
    _time_panel(ax[0, 2], t, 'speed (m/s)', 'Speed', tr.speed_mps)
    _time_panel(ax[1, 0], t, 'angle (deg)', 'Precession and nutation',
                {'precession phi': np.degrees(phi),
                 'nutation (spin axis from vertical)': nutation_deg})
    _time_panel(ax[1, 1], t, 'spin (Hz)', 'Spin rate', tr.spin_hz)
    _time_panel(ax[1, 2], t, 'chi = R omega / V', 'Tip-speed ratio', tr.chi())
    fig.suptitle(title or f'{tr.boomerang.name} / {tr.throw.name} ({tr.options.model})')
    fig.tight_layout()
    _save(fig, path)


def plot_coefficients(chi: np.ndarray, coeffs: dict[str, np.ndarray], path, title: str) -> None:
    """Averaged coefficients against chi, one panel per force/moment."""
    groups = [('Drag force', ('CD0', 'CDa')), ('Drag torque', ('CMz0', 'CMza')),
              ('Lift', ('CL0', 'CLa')), ('Rolling moment', ('CMX0', 'CMXa')),
              ('Pitching moment', ('CMY0', 'CMYa'))]
    fig, ax = plt.subplots(1, 5, figsize=(20, 4.2))
    for a, (label, names) in zip(ax, groups, strict=True):
        for name in names:
            a.plot(chi, coeffs[name], label=name)
        a.axvline(1.0, color='0.7', lw=0.8)
        a.set_xlabel('chi')
        a.set_title(label)
        a.legend()
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)


def plot_sweep(angles_deg: Sequence[float], inertia_kgm2: np.ndarray,
               trajectories: Sequence, path_inertia, path_paths) -> None:
    """Inertia vs joint angle and XY paths of a joint-angle sweep."""
    inertia = np.asarray(inertia_kgm2)
    fig, a = plt.subplots(figsize=(6, 4.5))
    for i, label in enumerate(('I_x', 'I_y', 'I_z')):
        a.plot(angles_deg, inertia[:, i] * 1e4, 'o-', label=label)
    a.set_xlabel('joint angle (deg)')
    a.set_ylabel('moment of inertia (1e-4 kg m^2)')
    a.legend()
    fig.tight_layout()
    _save(fig, path_inertia)
    fig, a = plt.subplots(figsize=(7, 6))
    for ang, tr in zip(angles_deg, trajectories, strict=True):
        a.plot(tr.position_m[:, 0], tr.position_m[:, 1], label=f'{ang:g} deg')
    a.plot(0, 0, 'ko')
    a.set_xlabel('x (m)')
    a.set_ylabel('y (m)')
    a.set_aspect('equal', adjustable='datalim')
    a.legend()
    fig.tight_layout()
    _save(fig, path_paths)


def plot_montecarlo(landing_xy_m: np.ndarray, path, title: str) -> None:
    """Scatter of landing points with the mean."""
    xy = np.asarray(landing_xy_m)
    fig, a = plt.subplots(figsize=(6.5, 6))
    a.scatter(xy[:, 0], xy[:, 1], s=6, alpha=0.5)
    a.plot(*xy.mean(axis=0), 'r+', ms=14, label='mean')
    a.plot(0, 0, 'ko', label='release')
    a.set_xlabel('x (m)')
    a.set_ylabel('y (m)')
    a.set_aspect('equal', adjustable='datalim')
    a.set_title(title)
    a.legend()
    fig.tight_layout()
    _save(fig, path)
