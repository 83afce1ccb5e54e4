# Copyright 2026 The boomerang-tracking authors
# SPDX-License-Identifier: Apache-2.0
"""Ranges CSV: header contract, empty quality cells, validation, the counting mode."""

import pytest

from uwb_driver.errors import RangesCsvError
from uwb_driver.ranges_csv import (
    HEADER,
    RangeRow,
    read_ranges_csv,
    read_ranges_csv_counted,
    write_ranges_csv,
)


def test_round_trip_with_and_without_quality(tmp_path):
    rows = [RangeRow(0, '4D18', '1151', 6.44, None), RangeRow(100, '4D18', '0CA8', 0.732, 100)]
    path = tmp_path / 'r.csv'
    write_ranges_csv(path, rows)
    text = path.read_text()
    assert text.splitlines()[0] == ','.join(HEADER) == 'stamp_ns,tag_id,anchor_id,range_m,quality'
    assert text.splitlines()[1] == '0,4D18,1151,6.440,'
    assert read_ranges_csv(path) == rows


def test_quality_column_optional(tmp_path):
    path = tmp_path / 'r.csv'
    path.write_text('anchor_id,stamp_ns,range_m,tag_id\n1c2d,5,1.5,4d18\n\n')
    assert read_ranges_csv(path) == [RangeRow(5, '4D18', '1C2D', 1.5, None)]


#: Structural problems: refused by both readers.
MALFORMED = [
    ('', 'empty file'),
    ('stamp_ns,tag_id,range_m\n', 'lacks anchor_id'),
    ('stamp_ns,tag_id,anchor_id,range_m,extra\n', 'header must be'),
    ('stamp_ns,tag_id,anchor_id,range_m,range_m\n', 'header must be'),
    ('stamp_ns,tag_id,anchor_id,range_m\n1.5,4D18,1C2D,1.0\n', "stamp_ns '1.5' is not an integer"),
    ('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2D,x\n', "range_m 'x' is not a number"),
    ('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2D\n', 'bad.csv:2: 3 fields, expected 4'),
    ('stamp_ns,tag_id,anchor_id,range_m,quality\n1,4D18,1C2D,1.0,256\n', 'quality'),
]
#: Bad values: refused by ``read_ranges_csv`` only.
INVALID = [
    ('stamp_ns,tag_id,anchor_id,range_m\n-5,4D18,1C2D,1.0\n', 'stamp_ns'),
    ('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2D,nan\n', 'range_m'),
    ('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2D,0\n', 'range_m'),
    ('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2DX,1.0\n', 'anchor_id'),
    ('stamp_ns,tag_id,anchor_id,range_m,quality\n1,4D18,1C2D,1.0,101\n', 'quality'),
]


@pytest.mark.parametrize('read,body,needle', [
    *[(read_ranges_csv, b, n) for b, n in MALFORMED + INVALID],
    *[(read_ranges_csv_counted, b, n) for b, n in MALFORMED],
])
def test_invalid_files(tmp_path, read, body, needle):
    path = tmp_path / 'bad.csv'
    path.write_text(body)
    with pytest.raises(RangesCsvError) as info:
        read(path)
    assert needle in str(info.value) and 'bad.csv' in str(info.value)


def test_error_names_line(tmp_path):
    path = tmp_path / 'bad.csv'
    path.write_text('stamp_ns,tag_id,anchor_id,range_m\n1,4D18,1C2D,1.0\n2,4D18,1C2D,-1\n')
    with pytest.raises(RangesCsvError, match=r'bad.csv:3: '):
        read_ranges_csv(path)


def test_write_failure_is_clean(tmp_path):
    with pytest.raises(RangesCsvError):
        write_ranges_csv(tmp_path / 'no' / 'r.csv', [])


def test_counted_mode_leaves_out_and_counts_bad_ranges_per_tag(tmp_path):
    path = tmp_path / 'r.csv'
    path.write_text('stamp_ns,tag_id,anchor_id,range_m,quality\n'
                    '-5,T1,A1,1.5,255\n1,4D18,1C2D,nan,\n2,4D18,1C2D,0,7\n'
                    '3,4D19,1C2D,-1,\n4,4d18,1c2d,2.0,150\n')
    read = read_ranges_csv_counted(path)
    assert read.rows == [RangeRow(-5, 'T1', 'A1', 1.5, None), RangeRow(4, '4d18', '1c2d', 2.0, 150)]
    assert read.rejected == {'4D18': {'non_finite': 1, 'non_positive': 1},
                             '4D19': {'non_positive': 1}}
    with pytest.raises(RangesCsvError, match='r.csv:2: stamp_ns'):
        read_ranges_csv(path)
