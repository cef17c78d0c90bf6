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

"""ride-comfort report: what the page says, that it stands alone, and its one-line errors."""

import base64
import contextlib
from html.parser import HTMLParser
import io
import json
from pathlib import Path
import re

from mcap.reader import make_reader
import pytest
from ride_comfort_ros.cli.main import main
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import get_typestore, Stores

POINTS = ('centre', 'front', 'rear')
IMU = [f'/carbody/{p}/imu' for p in POINTS]
PNG = b'\x89PNG\r\n\x1a\n'


class _Page(HTMLParser):
    """The page's tables (rows of cell texts), images, links and list items."""

    def __init__(self, text: str):
        super().__init__()
        self.tables, self.images, self.links, self.items = [], [], [], []
        self._cell = self._row = None
        self._in_li = False
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == 'table':
            self.tables.append([])
        elif tag == 'tr':
            self._row = []
            self.tables[-1].append(self._row)
        elif tag in ('td', 'th'):
            self._cell = ''
        elif tag == 'img':
            self.images.append(attrs.get('src', ''))
        elif tag == 'li':
            self._in_li = True
            self.items.append('')
        for name in ('href', 'src'):
            if name in attrs and tag != 'img':
                self.links.append(attrs[name])

    def handle_endtag(self, tag):
        if tag in ('td', 'th'):
            self._row.append(self._cell)
            self._cell = None
        elif tag == 'li':
            self._in_li = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell += data
        if self._in_li:
            self.items[-1] += data


def _run(argv) -> tuple[int, str]:
    """Run main() in this process (no interpreter start-up per call); return its stdout."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = main(argv)
    return code, out.getvalue()


@pytest.fixture(scope='module')
def simulated(tmp_path_factory):
    """Simulate a 310-s run (one whole evaluation period); report and replay --json it."""
    tmp = tmp_path_factory.mktemp('report')
    bag = tmp / 'sim'
    assert main(['simulate', '--speed', '250', '--duration', '310', '--seed', '4',
                 '--out', str(bag)]) == 0
    code, printed = _run(['report', str(bag), '--out', str(tmp / 'r')])
    assert code == 0 and printed.strip() == str(tmp / 'r' / 'report.html')
    code, printed = _run(['replay', str(bag), '--json'])
    replayed = json.loads(printed)
    page = (tmp / 'r' / 'report.html').read_text(encoding='utf-8')
    return tmp, bag, _Page(page), page, replayed


def _points_table(page: _Page) -> dict[str, list[str]]:
    (table,) = [t for t in page.tables if t[0][0] == 'point']
    return {row[0]: row for row in table[1:]}


def test_the_table_holds_replays_values_and_classes(simulated):
    _, _, page, _, replayed = simulated
    rows = _points_table(page)
    assert sorted(rows) == sorted(POINTS)
    for p in POINTS:
        en, cls, vert, ga, cls_ga, valid, rate = rows[p][1:8]
        assert en == f"{replayed['n_mv_en12299'][p]:.3f}"
        assert vert == f"{replayed['n_mv_vertical_en12299'][p]:.3f}"
        assert ga == f"{replayed['n_mv_gaussian'][p]:.3f}"
        assert int(valid) == replayed['valid_blocks'][p] == 61   # 310 s, 5 s settling
        assert float(rate) == 500.0
        # Table 1: N_MV 1-2 is good; this run's values (1.3-2.0) are all there
        assert cls == cls_ga == 'good'


# every value of the methods table, as replay --json keeps it: (quantity, axis) -> path
METHODS = {('N_MV standard (3 axes)', '–'): ('n_mv_en12299',),
           ('N_MV vertical (6·a_ZP95)', '–'): ('n_mv_vertical_en12299',),
           ('N_MV eq. (47)', '–'): ('n_mv_gaussian',),
           ('N_VD (standing)', '–'): ('n_vd',)}
METHODS.update({(quantity, a): ('iso2631', key, a) for key, quantity in (
    ('a_w_rms', 'a_w rms'), ('vdv', 'VDV'), ('mtvv', 'MTVV (largest 1-s rms)'),
    ('crest_factor', 'crest factor')) for a in 'xyz'})
METHODS.update({('Wz', a): ('sperling_wz', a) for a in 'xyz'})


def _methods_table(page: _Page) -> dict[tuple[str, str], dict[str, str]]:
    (table,) = [t for t in page.tables if t[0][:4] == ['method', 'quantity', 'axis', 'unit']]
    points = table[0][4:]
    return {(row[1], row[2]): dict(zip(points, row[4:])) | {'unit': row[3]}
            for row in table[1:]}


def _of(replayed: dict, path: tuple, point: str):
    value = replayed[path[0]][point]
    for key in path[1:]:
        value = value[key]
    return value


def test_the_methods_table_holds_replays_values(simulated):
    from ride_comfort_ros.comfort.sperling import scale_description
    _, _, page, text, replayed = simulated
    table = _methods_table(page)
    assert sorted(table) == sorted(METHODS)         # every value, none twice, none more
    nulls = 0
    for (quantity, axis), path in METHODS.items():
        for p in POINTS:
            value, cell = _of(replayed, path, p), table[quantity, axis][p]
            if value is None:                       # JSON null: no value
                assert cell == '–', (quantity, axis, p)
                nulls += 1
                continue
            number, _, words = cell.partition(' (')
            # printed to 4 significant digits: half a unit of the 4th is <= 5e-4 of it
            assert float(number) == pytest.approx(value, rel=5e-4), (quantity, axis, p)
            if quantity == 'Wz':
                assert words == scale_description(value) + ')', (axis, p)
    # the model has no lateral dynamics: y's crest factor (0 / 0) alone is null
    assert nulls == len(POINTS)
    assert table['VDV', 'z']['unit'] == 'm/s^1.75' and table['MTVV (largest 1-s rms)', 'x'][
        'unit'] == 'm/s²' and table['a_w rms', 'y']['unit'] == 'm/s²'
    # 310 s of Gaussian ride: peaks 3-5 rms, far from ISO 2631-1's 9
    assert 'No crest factor above 9' in text
    assert 'P_CT and P_DE (EN 12299) are not computed' in text


def test_a_bag_without_a_valid_block_gets_a_page_of_no_values(tmp_path, capsys):
    # 5 s: no whole 10-s spectrum segment and no valid block; the page says so (it was a
    # traceback: the spectra figure took the all-NaN PSD's limits), the exit status is 3
    bag = tmp_path / 'short'
    assert main(['simulate', '--speed', '250', '--duration', '5', '--out', str(bag)]) == 0
    assert _run(['report', str(bag), '--out', str(tmp_path / 'r')])[0] == 3
    assert 'Traceback' not in capsys.readouterr().err
    text = (tmp_path / 'r' / 'report.html').read_text(encoding='utf-8')
    assert 'No spectrum: no point had a whole 10-s segment of data.' in text
    table = _methods_table(_Page(text))
    assert sorted(table) == sorted(METHODS)
    assert all(row[p] == '–' for row in table.values() for p in POINTS)


def test_crest_factors_above_9_are_warned_per_point_and_axis():
    from ride_comfort_ros.reports.page import crest_warnings
    nan = float('nan')
    summary = {'iso2631': {'centre': {'crest_factor': {'x': 9.0, 'y': nan, 'z': 12.5}},
                           'rear': {'crest_factor': {'x': 9.01, 'y': 3.0, 'z': 4.0}}}}
    warned = crest_warnings(summary, ['centre', 'rear'])
    # 9 itself is not above 9; NaN (no rms) is no warning
    assert [w.split(' above')[0] for w in warned] == [
        'centre: crest factor 12.5 on z', 'rear: crest factor 9.0 on x']


def test_measured_vertical_rms_is_the_models(simulated):
    """The spectra the page plots: measured a_z rms against the model's, same band."""
    _, _, page, _, _ = simulated
    for p, row in _points_table(page).items():
        measured, model = float(row[8]), float(row[9])
        # 300 s of one seed: six seeds gave -3.5 to +0.9 % (the bending peak's few
        # independent cycles); 8 % is far outside chance and inside any wrong scaling
        # (a one- vs two-sided PSD is 41 % off in rms, a Hz vs rad/s one 150 %)
        assert measured == pytest.approx(model, rel=0.08)


def test_page_stands_alone_with_its_three_images(simulated):
    _, _, page, text, _ = simulated
    assert len(page.images) == 2      # N_MV and Cc against time; the spectra
    for src in page.images:
        head, data = src.split(',', 1)
        assert head == 'data:image/png;base64'
        assert base64.b64decode(data)[:8] == PNG
    assert page.links == []
    # nothing fetched from anywhere: no address, no script, no stylesheet link
    assert not re.search(r'https?://|<script|<link|url\(', text)


def test_the_run_and_its_making_are_shown(simulated):
    _, bag, page, text, _ = simulated
    (meta,) = [t for t in page.tables if t[0][0] == 'bag']
    values = {row[0]: row[1] for row in meta}
    # a key-value table: no header row, and no table starts with an empty one (issue 18)
    assert not any(all(cell == '' for cell in t[0]) for t in page.tables)
    assert values['bag: speed_kmh'] == '250' and values['bag: seed'] == '4'
    assert values['bag: kind'] == 'simulation'
    assert values['messages'] == json.dumps(dict.fromkeys(IMU, 155_000))
    assert 'at 250 km/h (speed from /vehicle/speed)' in text
    assert 'Warnings (0)' in text


def _copy_without_provenance(source: Path, out: Path, seconds: float) -> Path:
    """Copy the first seconds of ``source``'s IMU topics, no custom_data (rosbags' writer)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    (mcap_file,) = source.glob('*.mcap')
    with Writer(out, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {t: writer.add_connection(t, 'sensor_msgs/msg/Imu', typestore=store)
                       for t in IMU}
        with mcap_file.open('rb') as f:
            reader = make_reader(f)
            end = reader.get_summary().statistics.message_start_time + int(seconds * 1e9)
            for _, channel, message in reader.iter_messages(topics=IMU, ending_before=end):
                writer.write(connections[channel.topic], message.log_time, message.data)
    return out


def test_a_bag_without_its_speed_gets_the_model_from_speed(simulated):
    tmp, bag, _, _, _ = simulated
    plain = _copy_without_provenance(bag, tmp / 'plain', 30.0)
    assert _run(['report', str(plain), '--out', str(tmp / 'p1')])[0] == 0
    text = (tmp / 'p1' / 'report.html').read_text()
    assert ('No model spectrum: the bag has no /vehicle/speed and does not say its speed; '
            'give it with --speed KMH') in text
    assert all(row[9] == '–' for row in _points_table(_Page(text)).values())
    assert _run(['report', str(plain), '--speed', '250', '--out', str(tmp / 'p2')])[0] == 0
    text = (tmp / 'p2' / 'report.html').read_text()
    assert 'at 250 km/h (speed from --speed)' in text
    assert all(row[9] != '–' for row in _points_table(_Page(text)).values())


def test_warnings_are_listed(simulated, tmp_path):
    """A record shorter than an evaluation period: the short_record warning per point."""
    bag = tmp_path / 'short'
    assert main(['simulate', '--speed', '200', '--duration', '40', '--out', str(bag)]) == 0
    assert _run(['report', str(bag), '--out', str(tmp_path / 'r')])[0] == 0
    page = _Page((tmp_path / 'r' / 'report.html').read_text())
    assert len(page.items) == 3
    assert all(i.startswith(f'{p}: short_record: 7 valid 5-s blocks')
               for i, p in zip(page.items, POINTS))


def test_an_existing_output_is_refused_in_one_line(simulated, capsys):
    tmp, bag, _, _, _ = simulated
    before = (tmp / 'r' / 'report.html').read_bytes()
    assert main(['report', str(bag), '--out', str(tmp / 'r')]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f'ride-comfort: error: --out {tmp / "r"}: exists already; not overwriting '
                   '(--force replaces it)']
    assert (tmp / 'r' / 'report.html').read_bytes() == before


def test_a_missing_bag_is_one_line(tmp_path, capsys):
    assert main(['report', str(tmp_path / 'nope'), '--out', str(tmp_path / 'r')]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert 'nope' in line and not (tmp_path / 'r').exists() \
        and not (tmp_path / 'r.partial').exists()
