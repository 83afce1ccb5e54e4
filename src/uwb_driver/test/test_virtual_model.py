# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Virtual tag model: anchor choice, error model, own fix, determinism, trajectory input."""

import numpy as np
import pytest

from uwb_driver.anchors import Anchor, AnchorSet
from uwb_driver.errors import TrajectoryError, UwbDriverError, VirtualDeviceError
from uwb_driver.virtual import (
    DW1000_RANGE_QUANTUM_M,
    ErrorModel,
    TagSimulator,
    load_trajectory_csv,
    parse_trajectory_csv,
)
from uwb_driver.virtual.demo import demo_anchor_set, demo_trajectory_csv

P = np.array([2.0, -3.0, 4.0])


def _truth(anchors, p):
    return {a.id: float(np.linalg.norm(np.array(a.position_m) - p)) for a in anchors.anchors}


def test_four_nearest_in_range_nearest_first():
    anchors = demo_anchor_set()
    sim = TagSimulator(anchors, ErrorModel(sigma_m=0, bias_sigma_m=0), seed=1)
    ep = sim.epoch(0, 0.0, P)
    truth = _truth(anchors, P)
    nearest = sorted(truth, key=truth.get)[:4]
    assert [r.anchor_id for r in ep.ranges] == nearest
    for r, t in zip(ep.ranges, ep.true_ranges_m, strict=True):
        assert abs(r.range_m - t) <= DW1000_RANGE_QUANTUM_M / 2 + 1e-12
        assert abs(r.range_m / DW1000_RANGE_QUANTUM_M - round(r.range_m / DW1000_RANGE_QUANTUM_M)
                   ) < 1e-6
    assert ep.position is not None and np.allclose(ep.position.position_m, P, atol=0.05)
    assert ep.position.quality >= 95
    exact = TagSimulator(anchors, ErrorModel(sigma_m=0, bias_sigma_m=0, quantum_m=0), seed=1)
    fix = exact.epoch(0, 0.0, P).position
    assert np.allclose(fix.position_m, P, atol=1e-6) and fix.quality == 100


def test_max_range_and_max_anchors():
    anchors = demo_anchor_set()
    sim = TagSimulator(anchors, ErrorModel(max_range_m=16.0), seed=1, max_anchors_per_epoch=6)
    ep = sim.epoch(0, 0.0, np.array([-14.0, -14.0, 1.0]))
    assert all(t <= 16.0 for t in ep.true_ranges_m)
    assert len(ep.ranges) == 3
    sim8 = TagSimulator(anchors, seed=1, max_anchors_per_epoch=8)
    assert len(sim8.epoch(0, 0.0, P).ranges) == 8


def test_noise_statistics_bias_nlos_dropout():
    anchors = demo_anchor_set()
    em = ErrorModel(sigma_m=0.05, bias_sigma_m=0.0, bias_m={'A005': 0.3}, nlos_prob=0.1,
                    nlos_min_m=0.5, nlos_max_m=2.0, dropout_prob=0.05)
    sim = TagSimulator(anchors, em, seed=7)
    errs = {a.id: [] for a in anchors.anchors}
    nlos_errs, drops, total = [], 0, 0
    for k in range(3000):
        ep = sim.epoch(k, k * 0.1, P)
        for r, t, nl in zip(ep.ranges, ep.true_ranges_m, ep.nlos, strict=True):
            total += 1
            if r.range_m == 0.0:
                drops += 1
            elif nl:
                nlos_errs.append(r.range_m - t)
            else:
                errs[r.anchor_id].append(r.range_m - t)
    assert sim.biases_m['A005'] == 0.3
    assert abs(np.mean(errs['A005']) - 0.3) < 0.01
    los = np.concatenate([v for k, v in errs.items() if k != 'A005' and v])
    assert abs(np.std(los) - 0.05) < 0.005 and abs(np.mean(los)) < 0.005
    assert min(nlos_errs) > 0.5 - 0.3 and abs(len(nlos_errs) / total - 0.1 * 0.95) < 0.02
    assert abs(drops / total - 0.05) < 0.015


def test_deterministic_per_seed_and_index():
    anchors = demo_anchor_set()
    em = ErrorModel(nlos_prob=0.2, dropout_prob=0.1)
    a = TagSimulator(anchors, em, seed=11)
    b = TagSimulator(anchors, em, seed=11)
    c = TagSimulator(anchors, em, seed=12)
    assert a.biases_m == b.biases_m != c.biases_m
    assert a.epoch(5, 0.5, P).ranges == b.epoch(5, 0.5, P).ranges
    assert a.epoch(6, 0.6, P).ranges != c.epoch(6, 0.6, P).ranges
    assert a.epoch(9, 0.0, P).ranges == TagSimulator(anchors, em, seed=11).epoch(9, 0.0, P).ranges


def test_no_fix_with_fewer_than_three_ranges():
    anchors = AnchorSet('map', (Anchor('0001', (0.0, 0.0, 0.0)), Anchor('0002', (5.0, 0.0, 0.0))))
    ep = TagSimulator(anchors, seed=0).epoch(0, 0.0, P)
    assert len(ep.ranges) == 2 and ep.position is None


def test_noisy_fix_quality_drops():
    anchors = demo_anchor_set()
    clean = TagSimulator(anchors, ErrorModel(sigma_m=0.0, bias_sigma_m=0.0), seed=0)
    noisy = TagSimulator(anchors, ErrorModel(sigma_m=0.3), seed=0, max_anchors_per_epoch=8)
    q_clean = clean.epoch(0, 0, P).position.quality
    q_noisy = np.mean([noisy.epoch(k, 0, P).position.quality for k in range(50)])
    assert q_clean >= 95 and q_noisy < 80


@pytest.mark.parametrize('kw', [dict(sigma_m=-1), dict(nlos_prob=2), dict(dropout_prob=-0.1),
                                dict(nlos_min_m=2, nlos_max_m=1), dict(max_range_m=0),
                                dict(sigma_m=float('nan'))])
def test_error_model_validation(kw):
    with pytest.raises(VirtualDeviceError):
        TagSimulator(demo_anchor_set(), ErrorModel(**kw))


def test_trajectory_parse_interpolate_loop_hold_exit():
    tr = parse_trajectory_csv('t_s,x_m,y_m,z_m\n10,0,0,0\n12,2,4,6\n')
    assert tr.duration_s == 2.0
    assert np.allclose(tr.position_at(1.0), [1, 2, 3])
    assert np.allclose(tr.position_at(3.0, 'hold'), [2, 4, 6])
    assert np.allclose(tr.position_at(2.5, 'loop'), [0.5, 1, 1.5])
    assert tr.position_at(2.1, 'exit') is None
    demo = parse_trajectory_csv(demo_trajectory_csv())
    assert demo.position_m.shape[1] == 3 and demo.duration_s == pytest.approx(5.0)


@pytest.mark.parametrize('text', ['', 't_s,x_m,y_m\n0,1,2\n', 't_s,x_m,y_m,z_m\n',
                                  't_s,x_m,y_m,z_m\n0,1,2,x\n', 't_s,x_m,y_m,z_m\n0,1,2,nan\n',
                                  't_s,x_m,y_m,z_m\n1,0,0,0\n1,0,0,0\n'])
def test_trajectory_errors(text):
    with pytest.raises(TrajectoryError) as info:
        parse_trajectory_csv(text, 'traj.csv')
    assert isinstance(info.value, UwbDriverError) and 'traj.csv' in str(info.value)


def test_trajectory_file_errors_name_file_line_and_problem(tmp_path):
    path = tmp_path / 'f.csv'
    path.write_text('t_s,x_m,y_m,z_m\n0,1,2,3\n0,1,2,3\n')
    with pytest.raises(TrajectoryError, match=r'f\.csv:3: t_s 0\.0 after 0\.0: times must be '
                                              r'strictly increasing'):
        load_trajectory_csv(path)
    path.write_text('t_s,x_m,y_m,z_m\n0,1,2,3\n')
    assert load_trajectory_csv(path).t_s.tolist() == [0.0]
    with pytest.raises(TrajectoryError, match=r'f\.csv: needs at least 2 sample row\(s\), got 1'):
        load_trajectory_csv(path, min_samples=2)
    path.write_bytes(b'\xff\xfe')
    with pytest.raises(TrajectoryError, match=r'f\.csv: not UTF-8 text'):
        load_trajectory_csv(path)
    with pytest.raises(TrajectoryError, match='cannot read trajectory'):
        load_trajectory_csv(tmp_path)
