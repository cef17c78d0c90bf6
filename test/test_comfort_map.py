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

"""
The comfort map (issue 28, item 4) on synthetic located fleets (``located_fleet``).

A 20-km line with a bend, 10 runs of two vehicles in both directions from starts of their
own: a 300-m rough section (roughness x6: every run's mean square x6) is the worst cell and
a track fault; a vehicle x1.3 everywhere is a vehicle fault and no track fault; one vehicle
gives no vehicle call; no GNSS gives a report that says so. The GeoJSON is checked against
RFC 7946 and read by GDAL (pyogrio, QGIS's reader) where installed.
"""

import json
import math

from located_fleet import fleet, line_latlon, ROUGH
import numpy as np
import pytest
from ride_comfort_ros.cli.main import main
from ride_comfort_ros.reports import map_outputs
from ride_comfort_ros.reports.comfort_map import (cell_coordinates, comfort_map, geojson,
                                                  haversine, MapSettings, REPEATABLE, TRACK)


@pytest.fixture(scope='module')
def rough():
    """Make the target's fleet: the rough section, two healthy vehicles; and its map."""
    located = fleet()
    return located, comfort_map(located)


@pytest.fixture(scope='module')
def weak_vehicle():
    """No rough section; vehicle B 1.3 x the level of A everywhere."""
    return comfort_map(fleet(rough_factor=1.0, vehicle_factor={'B': 1.3}, seed=1))


def _section_distance(cmap, cell) -> float:
    """Metres from the cell's part of the line to the nearest point of the rough section."""
    lat, lon = line_latlon(np.linspace(*ROUGH, 31))
    cell_lon, cell_lat = np.asarray(cell_coordinates(cmap, cell)).T
    return float(min(haversine(a, b, lat, lon).min() for a, b in zip(cell_lat, cell_lon)))


def test_the_fleet_is_the_targets(rough):
    # 10 runs, two vehicles, both directions, starts of their own (else the test is easy)
    located, cmap = rough
    first = located.groupby('content_key')['distance_m'].idxmin()
    assert located['content_key'].nunique() == 10
    assert set(located['vehicle']) == {'A', 'B'}
    starts = located.loc[first, ['lat', 'lon']].to_numpy()
    assert haversine(*starts[0], *starts[1]) > 500      # different starts
    runs = located.groupby('content_key')['lon']
    assert {bool(np.sign(g.iloc[-1] - g.iloc[0]) > 0) for _, g in runs} == {True, False}
    assert 18_000 < cmap.length_m < 20_100
    # the line is the union of the runs, not the longest one: every second of every run
    # is placed on it, none further than 100 m from it
    assert all(r.placed == r.seconds > 0 and r.off_line == 0 for r in cmap.runs)
    assert cmap.notes == []


def test_the_worst_cell_is_the_rough_section_and_a_track_fault(rough):
    # the target: the worst cell within 200 m of the rough section, called a track fault;
    # every track-fault cell touches it, and no vehicle is called
    _, cmap = rough
    worst = cmap.worst_first()[0]
    assert _section_distance(cmap, worst) <= 200.0
    assert worst.fault == TRACK and worst.runs == 10 and worst.poor_vehicles == 2
    faults = cmap.track_faults()
    assert faults and all(_section_distance(cmap, c) <= 200.0 for c in faults)
    assert [v.vehicle for v in cmap.vehicles] == ['A', 'B']
    assert not any(v.fault for v in cmap.vehicles)
    # both vehicles' level is the same within 10 %: the rough cells do not move the median
    assert all(abs(v.median_ratio - 1) < 0.1 for v in cmap.vehicles)
    text = '\n'.join(map_outputs.markdown_lines(cmap))
    assert f'Track fault at {faults[0].start_m / 1000:.1f}' in text
    assert 'Vehicle fault' not in text


def test_a_vehicle_poor_everywhere_is_a_vehicle_fault(weak_vehicle):
    cmap = weak_vehicle
    calls = {v.vehicle: v for v in cmap.vehicles}
    assert calls['B'].fault and not calls['A'].fault
    # the numbers behind it: B about 1.3 x A, above it in (nearly) every shared cell
    assert 1.2 <= calls['B'].median_ratio <= 1.4
    assert calls['B'].worse_share >= 0.9 and calls['B'].shared_cells >= 80
    assert not cmap.track_faults()
    text = '\n'.join(map_outputs.markdown_lines(cmap))
    assert 'Vehicle fault: B is' in text and 'Track fault' not in text


def test_a_small_difference_is_no_vehicle_fault():
    # silence beats a false alarm: 4 % above the others everywhere (less than a weak
    # damper's 10 %, about what a car's load does) is reported, not called; 10 % is called
    cmap = comfort_map(fleet(rough_factor=1.0, vehicle_factor={'B': 1.04}, seed=2))
    calls = {v.vehicle: v for v in cmap.vehicles}
    assert not calls['B'].fault and 1.0 < calls['B'].median_ratio < 1.08
    cmap = comfort_map(fleet(rough_factor=1.0, vehicle_factor={'B': 1.1}, seed=2))
    calls = {v.vehicle: v for v in cmap.vehicles}
    assert calls['B'].fault and 1.08 < calls['B'].median_ratio < 1.15


def test_vehicles_at_different_speeds_are_not_compared():
    # comfort rises with speed: B 1.3 x A but at 240 km/h against 200 is not a vehicle fault
    cmap = comfort_map(fleet(rough_factor=1.0, vehicle_factor={'B': 1.3}, seed=1,
                             vehicle_speed={'A': 200.0, 'B': 240.0}))
    calls = {v.vehicle: v for v in cmap.vehicles}
    assert not calls['B'].fault and 'speeds differ' in calls['B'].why
    assert round(calls['B'].speed_kmh) == 240 and round(calls['B'].others_speed_kmh) == 200


def test_too_few_runs_say_so():
    cmap = comfort_map(fleet(runs=2))
    assert not cmap.track_faults() and cmap.vehicles == []
    assert any('too few to tell a track fault' in n for n in cmap.notes)
    assert any('too few runs to compare vehicles' in n for n in cmap.notes)


def test_one_vehicle_gives_no_vehicle_call_and_no_track_call(rough):
    cmap = comfort_map(fleet(vehicles=('A',)))
    assert cmap.vehicles == []
    assert not cmap.track_faults()
    # the rough section is still the worst place, poor in most runs: flagged, not called
    worst = cmap.worst_first()[0]
    assert worst.fault == REPEATABLE and _section_distance(cmap, worst) <= 200.0
    assert any('no vehicle comparison' in n for n in cmap.notes)
    text = '\n'.join(map_outputs.markdown_lines(cmap))
    assert 'Vehicle fault' not in text and 'Track fault' not in text
    assert 'Poor in most runs of one vehicle' in text


def test_one_run_is_a_map_without_calls(tmp_path):
    # report's single run: the map of that run, no fault call; the page's section names it
    from ride_comfort_ros.reports.page import map_section
    located = fleet(runs=1)
    html, written = map_section(located, tmp_path)
    assert sorted(p.name for p in written) == ['comfort_map.geojson', 'comfort_map.png']
    assert 'src="data:image/png;base64,' in html
    cmap = comfort_map(located)
    assert len(cmap.cells) >= 70 and all(c.runs == 1 and c.fault is None for c in cmap.cells)
    assert cmap.vehicles == [] and _section_distance(cmap, cmap.worst_first()[0]) <= 200.0
    assert 'Track fault at' not in html and 'Vehicle fault:' not in html
    assert 'one run: the map of this run' in html


def test_no_position_says_so_instead_of_a_map(tmp_path):
    from ride_comfort_ros.reports.page import map_section
    located = fleet(runs=3, gnss=False)
    cmap = comfort_map(located)
    assert cmap.reason.startswith('no located second has a position')
    assert cmap.cells == [] and map_outputs.write_map(cmap, tmp_path) == []
    assert 'no GNSS fix' in '\n'.join(map_outputs.markdown_lines(cmap))
    html, written = map_section(located, tmp_path)
    assert written == [] and 'no GNSS fix' in html and not list(tmp_path.iterdir())


def test_a_cc_value_is_placed_at_the_middle_of_its_window():
    # Cc is the rms of the 5 s before its stamp: placed at its stamp, a rough spot would
    # land 2.5 s x speed (139 m at 200 km/h) ahead in each direction, 280 m apart between
    # the two; placed at the window's middle both directions agree, to a 50-m cell
    located = fleet(runs=4, spread=0.0, scatter=0.0)
    cmap = comfort_map(located, MapSettings(cell_m=50.0))
    assert cmap.pairs is not None
    eastward = {r: bool(g.iloc[-1] > g.iloc[0]) for r, g in located.groupby('run')['lon']}
    peaks = {}
    for i, run in enumerate(cmap.runs):
        mine = cmap.pairs.run == i
        peaks[run.label] = cmap.pairs.cell[mine][np.argmax(cmap.pairs.value[mine])]
    east = {peaks[r] for r in peaks if eastward[r]}
    west = {peaks[r] for r in peaks if not eastward[r]}
    assert east and west and max(abs(a - b) for a in east for b in west) <= 1


def test_runs_on_another_line_are_left_out_and_named():
    # a run 5 km north of the line is on another line: said, and not in any cell
    located = fleet(runs=4)
    far = located['run'] == 'run_03'
    located.loc[far, 'lat'] = located.loc[far, 'lat'] + 0.045
    cmap = comfort_map(located)
    assert any('run_03' in n and 'another line' in n for n in cmap.notes)
    assert all(c.runs <= 3 for c in cmap.cells)


def _strict_json(text: str):
    def refuse(name):
        raise ValueError(f'{name} is not JSON')
    return json.loads(text, parse_constant=refuse)


def test_the_geojson_is_rfc_7946(rough, tmp_path):
    _, cmap = rough
    path = map_outputs.write_geojson(cmap, tmp_path / 'comfort_map.geojson')
    data = _strict_json(path.read_text(encoding='utf-8'))       # no NaN, no Infinity
    assert data['type'] == 'FeatureCollection' and 'crs' not in data    # 7946 4: WGS84 only
    assert len(data['features']) == len(cmap.cells)
    positions = []
    for feature in data['features']:
        assert feature['type'] == 'Feature'
        assert set(feature) == {'type', 'geometry', 'properties'}
        geometry = feature['geometry']
        assert geometry['type'] == 'LineString' and len(geometry['coordinates']) >= 2
        for position in geometry['coordinates']:
            assert len(position) == 2 and all(isinstance(v, float) for v in position)
            assert -180 <= position[0] <= 180 and -90 <= position[1] <= 90
        positions += geometry['coordinates']
        properties = feature['properties']
        assert all(v is None or isinstance(v, (str, int, float)) for v in properties.values())
        assert properties['end_m'] - properties['start_m'] <= cmap.settings.cell_m
    # longitude first (7946 3.1.1): the positions lie on the line read as (lon, lat), and
    # far from it read the other way
    lon, lat = np.asarray(positions).T
    line_lat, line_lon = line_latlon(np.arange(0, 20_001, 10.0))
    for a, b in zip(lat[::25], lon[::25]):
        assert haversine(a, b, line_lat, line_lon).min() < 10.0
    assert haversine(lon[0], lat[0], line_lat, line_lon).min() > 1e5
    # the bbox (7946 5): west, south, east, north, around every position
    west, south, east, north = data['bbox']
    assert (west, south, east, north) == (lon.min(), lat.min(), lon.max(), lat.max())
    # neighbouring cells meet: one line, cut
    features = data['features']
    for f, g in zip(features, features[1:]):
        if g['properties']['cell'] == f['properties']['cell'] + 1:
            assert f['geometry']['coordinates'][-1] == g['geometry']['coordinates'][0]
    worst = min(features, key=lambda f: f['properties']['rank'])
    assert worst['properties']['fault'] == TRACK and worst['properties']['runs'] == 10


def test_gdal_reads_the_geojson_as_it_is(rough, tmp_path):
    # an independent reader: GDAL's GeoJSON driver, the one QGIS (and geopandas) use
    pyogrio = pytest.importorskip('pyogrio')
    _, cmap = rough
    path = map_outputs.write_geojson(cmap, tmp_path / 'comfort_map.geojson')
    info = pyogrio.read_info(path)
    assert info['features'] == len(cmap.cells) and info['geometry_type'] == 'LineString'
    assert info['crs'] == 'EPSG:4326'
    assert {'cell', 'cc_median', 'cc_p95', 'runs', 'fault', 'worst_vehicle'} <= \
        set(info['fields'])
    _, bounds = pyogrio.read_bounds(path)
    assert np.all((bounds[0] > 8.5) & (bounds[2] < 8.95))        # x is the longitude
    assert np.all((bounds[1] > 50.0) & (bounds[3] < 50.3))
    _, _, _, fields = pyogrio.raw.read(path, columns=['cc_median'])
    assert np.allclose(fields[0], [round(c.cc_median, 4) for c in cmap.cells])


def test_the_png_has_the_line_a_scale_bar_and_north(rough, tmp_path):
    _, cmap = rough
    figure = map_outputs.map_figure(cmap)
    texts = [t.get_text() for t in figure.axes[0].texts]
    assert 'N' in texts                                          # the north arrow
    assert any(t in ('2 km', '5 km') for t in texts)             # the scale bar
    assert any(t.endswith(' km') and '–' in t for t in texts)    # the track fault named
    assert len(figure.axes) == 2                                 # the map and its colour bar
    map_outputs.pyplot().close(figure)
    written = map_outputs.write_map(cmap, tmp_path)
    assert (tmp_path / 'comfort_map.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert len(written) == 2


def _results(tmp_path, located=None):
    """Make a RESULTS directory: a bag row per run, and ``located`` under located/."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from ride_comfort_ros.fleet.located import schema
    from ride_comfort_ros.fleet.results import ResultsStore
    from ride_comfort_ros.fleet.rows import COLUMN_NAMES
    results = tmp_path / 'results'
    rows = [{**dict.fromkeys(COLUMN_NAMES), 'bag': f'/archive/run_{i:02d}',
             'content_key': f'key{i:02d}', 'kind': 'bag', 'point': 'centre'}
            for i in range(3)]
    ResultsStore(results).write(rows)
    if located is not None:
        (results / 'located').mkdir()
        table = pa.Table.from_pandas(located, schema=schema(), preserve_index=False)
        pq.write_table(table, results / 'located' / 'part-00000000000000000001-1-00001.parquet')
    return results


def test_fleet_report_draws_the_map_from_located(tmp_path, capsys):
    results = _results(tmp_path, fleet())
    assert main(['fleet-report', str(results), '--out', str(tmp_path / 'report')]) == 0
    names = sorted(p.split('/')[-1] for p in capsys.readouterr().out.split())
    assert names == ['comfort_map.geojson', 'comfort_map.png', 'report.md']
    report = (tmp_path / 'report' / 'report.md').read_text()
    assert '## Comfort by place' in report and 'Track fault at' in report
    assert '![comfort map](comfort_map.png)' in report
    data = _strict_json((tmp_path / 'report' / 'comfort_map.geojson').read_text())
    # --cell-size: 400-m cells, half as many
    assert main(['fleet-report', str(results), '--out', str(tmp_path / 'wide'),
                 '--cell-size', '400']) == 0
    wide = _strict_json((tmp_path / 'wide' / 'comfort_map.geojson').read_text())
    assert math.isclose(len(wide['features']), len(data['features']) / 2, abs_tol=1)
    assert {f['properties']['end_m'] - f['properties']['start_m']
            for f in wide['features'][1:-1]} == {400.0}


def test_fleet_report_without_located_is_as_before(tmp_path, capsys):
    results = _results(tmp_path)
    assert main(['fleet-report', str(results), '--out', str(tmp_path / 'report')]) == 0
    assert [p.split('/')[-1] for p in capsys.readouterr().out.split()] == ['report.md']
    report = (tmp_path / 'report' / 'report.md').read_text()
    assert 'No located seconds in the results' in report


def test_fleet_report_refuses_a_cell_size_of_none(tmp_path, capsys):
    results = _results(tmp_path)
    assert main(['fleet-report', str(results), '--out', str(tmp_path / 'r'),
                 '--cell-size', '0']) == 2
    assert capsys.readouterr().err.strip() == \
        'ride-comfort: error: --cell-size 0: must be a positive number of metres'


def test_a_located_table_without_positions_in_fleet_report(tmp_path, capsys):
    results = _results(tmp_path, fleet(runs=2, gnss=False))
    assert main(['fleet-report', str(results), '--out', str(tmp_path / 'report')]) == 0
    assert [p.split('/')[-1] for p in capsys.readouterr().out.split()] == ['report.md']
    assert 'no GNSS fix' in (tmp_path / 'report' / 'report.md').read_text()


def test_the_located_table_may_come_as_columns(rough):
    # report builds the table in memory: a mapping of columns gives the same map
    located, cmap = rough
    columns = {name: located[name].tolist() for name in located.columns}
    again = comfort_map(columns)
    assert [(c.index, c.cc_median) for c in again.cells] == \
        [(c.index, c.cc_median) for c in cmap.cells]
    assert geojson(again) == geojson(cmap)


def test_report_of_one_run_gets_its_map_when_located_seconds_are_there(tmp_path, capsys):
    # report: a run with GNSS (the simulator's route) gets the page's map section and the
    # two files beside it, from its own located seconds (pipeline.records.located_seconds,
    # the columns fleet writes); without GNSS the page is test_report's, unchanged
    bag = tmp_path / 'run'
    assert main(['simulate', '--speed', '200', '--duration', '60', '--route', 'default',
                 '--out', str(bag)]) == 0
    capsys.readouterr()
    assert main(['report', str(bag), '--out', str(tmp_path / 'mapped')]) in (0, 3)
    printed = capsys.readouterr().out.split()
    assert sorted(p.split('/')[-1] for p in printed) == \
        ['comfort_map.geojson', 'comfort_map.png', 'report.html']
    page = (tmp_path / 'mapped' / 'report.html').read_text()
    section = page.split('<h2>Comfort by place</h2>')[1].split('<h2>')[0]
    assert '<img alt="comfort map" src="data:image/png;base64,' in section
    assert 'one run: the map of this run' in section
