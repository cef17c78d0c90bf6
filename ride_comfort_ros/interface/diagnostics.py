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
What /diagnostics says about a point, as plain data (the node and the bag writer wrap it).

Levels describe the estimator's health, as a health monitor reads them (diagnostic_msgs):
OK while data flow and the values are valid, WARN when a data incident (gap, NaN, bad
stamps) is behind the latest value, ERROR when a point cannot be evaluated (a sample rate
the weightings cannot serve), STALE when data stop. The ride's comfort class is a value
(``comfort_class_en12299``) and in the message, never the level: a poor ride is not a
hardware fault.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
import math

from ..comfort.estimator import ComfortUpdate
from ..comfort.indices import comfort_class
from ..comfort.seat_comfort import SeatUpdate

OK, WARN, ERROR, STALE = 0, 1, 2, 3          # diagnostic_msgs/DiagnosticStatus levels
HARDWARE_ID_PREFIX = 'ride_comfort/'
# comfort_class_en12299 when there is no Table 1 class (yet): said, never left empty
WARMING_UP, NO_DATA = 'warming up', 'no data'


@dataclass(frozen=True)
class PointStatus:
    """One DiagnosticStatus, ROS-free."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: tuple[tuple[str, str], ...]


def point_status(point: str, update: ComfortUpdate | None, stale: bool = False,
                 problem: str = '', failure: str = '',
                 extra: tuple[tuple[str, str], ...] = (), received: bool = True,
                 warm_up: str = '', period: tuple[tuple[str, float], ...] = ()
                 ) -> PointStatus:
    """
    Status of ``point`` after ``update`` (None: no block yet).

    Before a value exists the status says why, never an OK with an empty class: STALE
    before any data (``received`` false) or when data stopped; OK "warming up" (with
    ``warm_up``, what the estimator still measures) while data arrives and the first
    value is not there yet (WARN if an incident excluded the blocks so far).
    ``failure``: the point cannot be evaluated at all (e.g. a refused sample rate): ERROR.
    ``extra``: key-values appended (sample rate, mounting). ``period``: the latest closed
    evaluation period's values by field (``messages.named_period_values``), shown as
    ``period_<field>`` beside the rolling values.
    """
    name = f'ride_comfort: {point}'
    hardware_id = HARDWARE_ID_PREFIX + point
    suffix = f'; {problem}' if problem else ''
    if failure:
        return PointStatus(ERROR, name, failure, hardware_id, extra)
    if not received:
        return PointStatus(STALE, name, 'no data yet' + suffix, hardware_id,
                           (('comfort_class_en12299', NO_DATA),) + tuple(extra))
    if stale:
        return PointStatus(STALE, name, 'data stopped' + suffix, hardware_id, extra)
    if update is None:
        return PointStatus(OK, name, 'warming up' + (f': {warm_up}' if warm_up else '')
                           + suffix, hardware_id,
                           (('comfort_class_en12299', WARMING_UP), ('warming_up', 'true'),
                            ('valid_blocks', '0')) + tuple(extra))
    n_mv = update.n_mv_en12299
    level = WARN if problem else OK          # health: an incident since the last valid block
    if not math.isnan(n_mv):
        cls = comfort_class(n_mv)
        message = f'N_MV {n_mv:.2f} ({cls})'
        if update.warming_up:
            message += f', warming up ({update.valid_blocks} blocks)'
    else:            # blocks closed, none valid yet: WARN when an incident excluded them
        cls = WARMING_UP
        message = 'warming up: no valid block yet'
    values = (('n_mv_en12299', f'{n_mv:.4f}'),
              ('n_mv_vertical_en12299', f'{update.n_mv_vertical_en12299:.4f}'),
              ('n_mv_gaussian', f'{update.n_mv_gaussian:.4f}'),
              ('comfort_class_en12299', cls),
              ('comfort_class_gaussian', comfort_class(update.n_mv_gaussian) or cls),
              ('block_rms_weighted', f'{update.block_rms:.5f}'),
              ('warming_up', str(update.warming_up).lower()),
              ('valid_blocks', str(update.valid_blocks)),
              ('block_end_stamp', f'{update.stamp_ns / 1e9:.3f}')) \
        + tuple((_period_key(key), _period_text(key, value)) for key, value in period) \
        + tuple(extra)
    return PointStatus(level, name, message + suffix, hardware_id, values)


def _period_key(field: str) -> str:
    """Return a period field's status key: ``period_<field>`` (``period_duration`` as it is)."""
    return field if field.startswith('period_') else f'period_{field}'


def _period_text(key: str, value: float) -> str:
    """Return a period value as a status shows it: a count whole, a stamp to the ms."""
    if key == 'valid_blocks':
        return str(int(value))
    return f'{value:.3f}' if key == 'end_stamp' else f'{value:.4f}'


def seat_status(seat: str, update: SeatUpdate | None, waiting: str = '') -> PointStatus:
    """
    Status of ``seat`` after ``update`` (None: no block closed on its three sensors yet).

    The rolling N_VA with its class, the four P95 and the blocks it is over. ``waiting``
    names a sensor whose data stopped or never came (``floor /cab/imu: data stopped``):
    STALE with that reason, as its point's own status is, for a value that cannot move on.
    """
    name, hardware_id = f'ride_comfort: seat {seat}', f'{HARDWARE_ID_PREFIX}seat/{seat}'
    if update is None:
        return PointStatus(STALE if waiting else OK, name, waiting or 'warming up: no block '
                           'closed on all three sensors yet', hardware_id,
                           (('comfort_class_en12299', WARMING_UP), ('warming_up', 'true'),
                            ('valid_blocks', '0')))
    if math.isnan(update.n_va):
        cls, message = WARMING_UP, 'warming up: no block valid on all three sensors yet'
    else:
        cls = comfort_class(update.n_va)
        message = f'N_VA {update.n_va:.2f} ({cls})'
        if update.warming_up:
            message += f', warming up ({update.valid_blocks} blocks)'
    values = (('n_va', f'{update.n_va:.4f}'), ('comfort_class_en12299', cls),
              ('a_zp95_floor', f'{update.a_zp95_floor:.5f}'),
              ('a_ya95', f'{update.a_ya95:.5f}'), ('a_za95', f'{update.a_za95:.5f}'),
              ('a_xd95', f'{update.a_xd95:.5f}'),
              ('warming_up', str(update.warming_up).lower()),
              ('valid_blocks', str(update.valid_blocks)),
              ('block_end_stamp', f'{update.stamp_ns / 1e9:.3f}'))
    return PointStatus(STALE if waiting else OK, name,
                       message + (f'; {waiting}' if waiting else ''), hardware_id, values)


CONDITION_NAME = 'ride_comfort: condition'


def of_vehicle(status: PointStatus, namespace: str = '/', vehicle_id: str = '') -> PointStatus:
    """
    Return ``status`` as the node in ``namespace`` on vehicle ``vehicle_id`` publishes it.

    /diagnostics is global: two vehicles' estimators publish there side by side, so the
    name carries the node's namespace (``veh1/ride_comfort: centre``) and the hardware id
    the vehicle (``ride_comfort/ICE-4711/centre``). In the root namespace and with no
    vehicle id both are as before (a monitor's existing rules still match).
    """
    prefix = namespace.strip('/')
    tail = status.hardware_id[len(HARDWARE_ID_PREFIX):]
    return replace(status, name=f'{prefix}/{status.name}' if prefix else status.name,
                   hardware_id=HARDWARE_ID_PREFIX + (f'{vehicle_id}/' if vehicle_id else '')
                   + tail)


def condition_status(answer: dict | None, waiting: str = '') -> PointStatus:
    """
    Return the vehicle's condition from the latest identification (``contract``).

    WARN when any parameter is ``degraded`` (the message names them), OK otherwise; before
    the first identification OK with ``waiting`` (how much data is still to come); STALE
    when the last one could not be made (no speed, no data: the first reason). Where the
    model does not describe the record (``fit``), OK with no verdict and the reason: no
    alarm, no all-clear.
    """
    values: list[tuple[str, str]] = []
    if answer is None:
        return PointStatus(OK, CONDITION_NAME, waiting or 'waiting for data',
                           HARDWARE_ID_PREFIX + 'condition', ())
    from ..condition.identification import NAMES
    degraded = [n for n in NAMES if answer['verdicts'][n] == 'degraded']
    for n in NAMES:
        item = answer[n]
        if item['value'] is None:
            values.append((n, f"none: {item['reason']}"))
        else:
            lo, hi = item['ci95']
            values.append((n, f"{item['value']:.4g} [{lo:.4g}, {hi:.4g}] "
                              f"{answer['verdicts'][n]}"))
    values += [('speed_kmh', f"{answer['speed_kmh']:.1f}"),
               ('duration_s', f"{answer['duration_s']:.0f}")]
    fit = answer.get('fit') or {}
    if fit.get('adequate') is False:
        from ..condition.identification import NOT_DESCRIBED
        return PointStatus(OK, CONDITION_NAME, f"no verdict: {NOT_DESCRIBED}: {fit['reason']}",
                           HARDWARE_ID_PREFIX + 'condition', tuple(values))
    if all(answer[n]['value'] is None for n in NAMES):
        return PointStatus(STALE, CONDITION_NAME,
                           f"not identified: {answer[NAMES[0]]['reason']}",
                           HARDWARE_ID_PREFIX + 'condition', tuple(values))
    if degraded:
        message = 'degraded: ' + ', '.join(
            f"{n} {answer[n]['value']:.3g} ({answer['change'][n]:+.0%})" for n in degraded)
        return PointStatus(WARN, CONDITION_NAME, message, HARDWARE_ID_PREFIX + 'condition',
                           tuple(values))
    inconclusive = [n for n in NAMES if answer['verdicts'][n] == 'inconclusive']
    message = 'ok' + (f" ({', '.join(inconclusive)} inconclusive)" if inconclusive else '')
    return PointStatus(OK, CONDITION_NAME, message, HARDWARE_ID_PREFIX + 'condition',
                       tuple(values))
