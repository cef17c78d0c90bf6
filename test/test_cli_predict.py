# Copyright 2026 ride_comfort_ros contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""`ride-comfort predict` and `figures`: the command-line contract."""

import json

import numpy as np
import pytest
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.model import paper


def run_json(capsys, *argv):
    assert main(['predict', *argv, '--json']) == 0
    return [json.loads(line) for line in capsys.readouterr().out.splitlines()]


def test_grid_is_full_product(capsys):
    rows = run_json(capsys, '--speed', '200,250,300', '--set', 'bending_frequency=6,12',
                    '--set', 'traction_stiffness=2e6,4e6')
    assert len(rows) == 3 * 2 * 2
    keys = {(r['speed_kmh'], r['bending_frequency'], r['traction_stiffness']) for r in rows}
    assert len(keys) == 12
    quote = next(r for r in rows if r['speed_kmh'] == 200 and r['bending_frequency'] == 6
                 and r['traction_stiffness'] == 4e6)
    # Fig. 4 quote, as in test_paper_results (+-0.02)
    np.testing.assert_allclose([quote['n_mv'][p] for p in paper.POINTS],
                               paper.FIG4_QUOTES[6.0], atol=0.02)
    assert quote['weighting'] == 'en12299' and quote['track'] == 'low'


def test_a_standing_train_has_no_excitation(capsys):
    # issue 20 (6): speed 0 (at a platform) was refused, and eq. (37) divides by V; the still
    # track excites nothing, so every value is 0, and a speed beside it is unchanged
    rows = run_json(capsys, '--speed', '0,250')
    assert rows[0]['speed_kmh'] == 0.0
    assert all(rows[0][key][p] == 0.0 for key in ('n_mv', 'a_rms_weighted') for p in paper.POINTS)
    alone = run_json(capsys, '--speed', '250')[0]
    for key in ('n_mv', 'a_rms_weighted'):   # 1e-12: the einsum sums a 2-speed grid in
        for p in paper.POINTS:               # another order (last-bit differences)
            assert rows[1][key][p] == pytest.approx(alone[key][p], rel=1e-12)


def test_n_mv_is_eq47_of_a_rms_weighted(capsys):
    row = run_json(capsys, '--speed', '250')[0]
    for p in paper.POINTS:
        assert row['n_mv'][p] == pytest.approx(6 * 1.6448536 * row['a_rms_weighted'][p],
                                               rel=1e-7)


def test_track_and_roughness(capsys):
    low = run_json(capsys, '--speed', '250')[0]['n_mv']['centre']
    high = run_json(capsys, '--speed', '250', '--track', 'high')[0]['n_mv']['centre']
    by_a = run_json(capsys, '--speed', '250', '--set', 'track_roughness_A=4.032e-7')[0]
    assert high / low == pytest.approx((4.032e-7 / 1.080e-6) ** 0.5, rel=1e-9)
    assert by_a['n_mv']['centre'] == pytest.approx(high, rel=1e-12)


def test_iso_weighting_option(capsys):
    en = run_json(capsys, '--speed', '250')[0]
    iso = run_json(capsys, '--speed', '250', '--weighting', 'iso2631')[0]
    assert iso['weighting'] == 'iso2631'
    # the bending peak at ~8 Hz dominates; the sets differ by <= 13 % there (docs/model.md)
    ratio = iso['n_mv']['centre'] / en['n_mv']['centre']
    assert 0.9 < ratio < 1.15 and ratio != 1.0


def test_readable_table(capsys):
    assert main(['predict', '--speed', '250']) == 0
    out = capsys.readouterr().out
    assert 'eq. 47' in out and 'N_MV centre' in out and '(good)' in out


@pytest.mark.parametrize('argv,message', [
    (['--speed', 'fast'], "--speed 'fast': 'fast' is not a number"),
    (['--speed', '-10'], 'must be non-negative'),      # 0 is a train standing
    (['--speed', '250', '--set', 'carbody_mass=-3'], "'carbody_mass' = -3: must be positive"),
    (['--speed', '250', '--set', 'nothing=3'], "unknown parameter 'nothing'"),
    # the reproductions: a LinAlgError traceback (1e300), nan with exit 0 (1e-30)
    (['--speed', '250', '--set', 'carbody_mass=1e300'], '= 1e+300: outside 5000 to 200000 kg'),
    (['--speed', '250', '--set', 'carbody_mass=1e-30'], '= 1e-30: outside 5000 to 200000 kg'),
    (['--speed', '250', '--set', 'EI=1e300'], "'EI' = 1e+300: outside"),
    (['--speed', '250', '--set', 'EI=1e8'], "'EI' = 1e+08 gives a bending frequency of 1.42"),
    (['--speed', '1e6'], "'speed_kmh' = 1e+06: outside 0 to 500 km/h (faster, the ORE B176"),
    (['--speed', '250', '--set', 'carbody_mass'], 'expected NAME=VALUE'),
    (['--speed', '250', '--set', 'seed=3'], 'not a parameter this command varies'),
    (['--speed', '250', '--config', '/nonexistent.yaml'], 'not found'),
])
def test_bad_input_one_line_exit_2(cli, argv, message):
    code, out, err = cli(['predict', *argv])
    assert code == 2
    assert message in err and 'Traceback' not in err
    assert len(err.strip().splitlines()) == 1 and out == ''


def test_figures_written(tmp_path, capsys):
    root, tmp_path = tmp_path, tmp_path / 'figures'
    assert main(['figures', '--out', str(tmp_path)]) == 0
    for n in range(2, 8):
        (png,) = tmp_path.glob(f'fig{n}_*.png')
        assert png.stat().st_size > 20_000
    table4 = (tmp_path / 'table4_traction_stiffness.csv').read_text().splitlines()
    assert len(table4) == 11 and table4[1].startswith('0.1,')
    ours, theirs = map(float, table4[1].split(',')[1:3])
    assert abs(ours - theirs) < 0.035
    for n in (3, 5, 6):
        (table,) = tmp_path.glob(f'table{n}_*.md')
        assert table.read_text().count('\n|') >= 6   # header, rule and >= 5 rows
    # the outputs rule: an existing output is kept, a missing parent is not created
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}
    capsys.readouterr()
    assert main(['figures', '--out', str(tmp_path)]) == 2
    assert capsys.readouterr().err == (f'ride-comfort: error: --out {tmp_path}: exists already; '
                                       'not overwriting (--force replaces it)\n')
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
    assert main(['figures', '--out', str(root / 'no' / 'figures')]) == 2
    assert capsys.readouterr().err == (f'ride-comfort: error: --out {root / "no" / "figures"}: '
                                       f'directory {root / "no"} does not exist\n')
    assert not (root / 'no').exists()
