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
Vertical track irregularity: the ORE B176 spectrum (eq. 35-37).

Convention (docs/model.md): Omega is the wavenumber (rad/m) and S is two-sided in the Fourier
convention ``sigma^2 = (1/2pi) int_{-inf}^{inf} S dOmega = (1/pi) int_0^inf S dOmega``.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import expm, solve_continuous_lyapunov
from scipy.signal import lfilter

from ..errors import ParameterError

OMEGA_C = 0.8246   # rad/m
OMEGA_R = 0.0206   # rad/m
ROUGHNESS_A = {'high': 4.032e-7, 'low': 1.080e-6}   # rad*m
TRACK_QUALITIES = ('low', 'high')                   # the config's choice list

# The spectrum stands for measured track geometry, which is specified up to wavelengths of
# 150 m (vertical, EN 13848's longest band, D3); longer waves are the formula's
# extrapolation. The faster the run, the more of the comfort band they reach: for the
# package's vehicle (bending 6-14 Hz) they carry <= 2.4 % of the weighted carbody variance
# at 500 km/h, 5 % at 550 and up to 13 % at 600 (14 Hz; test_time_vs_frequency.py pins the
# first and the last).
# The simulation itself holds to the prediction there even at the lowest sample rate
# (100 Hz: -2.8 % at 500 km/h, test_time_vs_frequency.py), so the spectrum sets the limit.
LONGEST_WAVELENGTH = 150.0   # m
MAX_SPEED_KMH = 500.0        # km/h
SPEED_LIMIT_REASON = ('faster, the ORE B176 spectrum is used beyond the 150 m wavelengths '
                      'it describes')


def roughness_for(track_quality: str) -> float:
    """Coefficient A (rad*m) of a named track quality level."""
    try:
        return ROUGHNESS_A[track_quality]
    except KeyError:
        raise ParameterError(f'track quality {track_quality!r}: must be one of '
                             f"{', '.join(TRACK_QUALITIES)}") from None


def spatial_psd(wavenumber: np.ndarray, roughness: float, omega_c: float = OMEGA_C,
                omega_r: float = OMEGA_R) -> np.ndarray:
    """
    S(Omega) of eq. (35), m^2/(rad/m), at wavenumber Omega (rad/m).

    ``omega_c``, ``omega_r`` (rad/m): the corners, ORE B176's unless given (a real track
    has the formula's shape only roughly; the identification fits them).
    """
    w2 = np.square(wavenumber)
    return roughness * omega_c ** 2 / ((w2 + omega_r ** 2) * (w2 + omega_c ** 2))


def temporal_psd(omega: np.ndarray, speed: np.ndarray | float, roughness: float,
                 omega_c: float = OMEGA_C, omega_r: float = OMEGA_R) -> np.ndarray:
    """G(omega) = S(omega/V)/V of eq. (36)-(37), m^2/(rad/s); ``speed`` V in m/s."""
    return spatial_psd(np.asarray(omega) / speed, roughness, omega_c, omega_r) / speed


def variance(roughness: float) -> float:
    """sigma^2 = (1/pi) int_0^inf S dOmega in closed form (m^2)."""
    # int_0^inf dx / ((x^2+r^2)(x^2+c^2)) = pi / (2 r c (r + c))
    return roughness * OMEGA_C ** 2 / (2.0 * OMEGA_R * OMEGA_C * (OMEGA_R + OMEGA_C))


KMH = 1.0 / 3.6   # m/s per km/h: speed is in km/h only at the user interface


def shaping_filter(roughness: float, omega_c: float = OMEGA_C,
                   omega_r: float = OMEGA_R) -> tuple[np.ndarray, np.ndarray]:
    """
    State-space shaping filter of eq. (35) in space: ``dX/dx = F X + G w(x)``.

    ``X = [eta, d eta/dx]``; ``w`` is unit white noise in distance (two-sided PSD 1). The
    transfer function ``Omega_c sqrt(A) / ((i Omega + Omega_r)(i Omega + Omega_c))`` gives
    ``|H|^2 = S(Omega)`` in the convention of docs/model.md.
    """
    f = np.array([[0.0, 1.0], [-omega_r * omega_c, -(omega_r + omega_c)]])
    g = np.array([0.0, omega_c * np.sqrt(roughness)])
    return f, g


class TrackProfile:
    """
    A seeded random vertical profile of the track, generated ahead on a spatial grid.

    The profile is a Gauss-Markov process in distance, sampled exactly on a grid of step
    ``grid_step`` (m) with the transition ``X_{n+1} = Phi X_n + w_n`` (``Phi = e^{F dx}``,
    ``cov w = P - Phi P Phi^T``, P the stationary covariance). It starts in the stationary
    state, so there is no transient to discard. Values between grid points are cubic Hermite
    interpolants of (eta, eta'), so every axle reads the same continuous function of
    position: axle signals are exact delayed copies of each other.

    Random numbers come in fixed blocks of ``BLOCK`` grid points, block b drawn from
    ``SeedSequence([seed, b])``: the samples depend on the seed only, never on how the
    caller chunks its requests. Memory is bounded: the grid behind ``forget_before`` is
    dropped. ``shape``: the spectrum's corners (Omega_c, Omega_r), rad/m (off-ORE tracks
    for the identification's study).
    """

    BLOCK = 4096

    def __init__(self, roughness: float, seed: int, start: float = 0.0,
                 grid_step: float = 0.05, shape: tuple[float, float] = (OMEGA_C, OMEGA_R)):
        f, g = shaping_filter(roughness, *shape)
        self.roughness = roughness
        self.seed = int(seed)
        self.grid_step = grid_step
        stationary = solve_continuous_lyapunov(f, -np.outer(g, g))
        phi = expm(f * grid_step)
        noise = stationary - phi @ stationary @ phi.T
        # modal form of the 2-state recursion: each coordinate is an AR(1), run by lfilter
        eigenvalues, vectors = np.linalg.eig(f)
        order = np.argsort(eigenvalues.real)
        eigenvalues, vectors = eigenvalues.real[order], vectors.real[:, order]
        self._to_state = vectors
        self._to_modal = np.linalg.inv(vectors)
        self._decay = np.exp(eigenvalues * grid_step)                  # (2,)
        self._noise_factor = self._to_modal @ np.linalg.cholesky(noise)
        self._origin = start                                           # position of index 0
        self._first = 0                                                # index of _values[0]
        self._values = np.empty((0, 2))                                # rows: eta, eta'
        self._next_block = 0
        rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([self.seed, 2 ** 32])))
        self._modal_state = self._to_modal @ (np.linalg.cholesky(stationary)
                                              @ rng.standard_normal(2))

    def _draw_block(self, block: int, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Grid values (BLOCK, 2) of ``block`` from the modal state at its start; end state."""
        rng = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence([self.seed, block])))
        noise = self._noise_factor @ rng.standard_normal((2, self.BLOCK))     # modal noise
        modal = np.empty((2, self.BLOCK + 1))
        modal[:, 0] = state
        for i in range(2):   # y_{n+1} = d y_n + w_n for each modal coordinate
            modal[i, 1:], _ = lfilter([1.0], [1.0, -self._decay[i]], noise[i],
                                      zi=[self._decay[i] * state[i]])
        return (self._to_state @ modal[:, :-1]).T, modal[:, -1]

    def _generate_block(self) -> np.ndarray:
        values, self._modal_state = self._draw_block(self._next_block, self._modal_state)
        self._next_block += 1
        return values

    def _ensure(self, position: float) -> None:
        needed = int(np.floor((position - self._origin) / self.grid_step)) + 2
        have = self._first + len(self._values)
        if have < needed:
            blocks = [self._generate_block() for _ in range(-(-(needed - have) // self.BLOCK))]
            self._values = np.vstack([self._values] + blocks)

    def forget_before(self, position: float) -> None:
        """Drop grid points behind ``position`` (m): no later request may go there."""
        drop = int(np.floor((position - self._origin) / self.grid_step)) - 1 - self._first
        if drop > 0:
            self._values = self._values[drop:]
            self._first += drop

    def sample(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Irregularity eta (m) and slope d eta/dx (1) at ``positions`` (m), any shape."""
        positions = np.asarray(positions, dtype=float)
        self._ensure(float(positions.max()))
        u = (positions - self._origin) / self.grid_step
        index = np.floor(u).astype(np.int64)
        if index.min() < self._first:
            raise ValueError('track position requested behind the forgotten part of the grid')
        return _hermite(self._values, index - self._first, u - index, self.grid_step)


def _hermite(values: np.ndarray, i: np.ndarray, t: np.ndarray, grid_step: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """Cubic Hermite value and slope between grid rows ``i`` and ``i + 1`` at fraction t."""
    y0, y1 = values[i, 0], values[i + 1, 0]
    d0, d1 = values[i, 1] * grid_step, values[i + 1, 1] * grid_step
    t2, t3 = t * t, t * t * t
    eta = (2 * t3 - 3 * t2 + 1) * y0 + (t3 - 2 * t2 + t) * d0 \
        + (-2 * t3 + 3 * t2) * y1 + (t3 - t2) * d1
    slope = ((6 * t2 - 6 * t) * (y0 - y1) + (3 * t2 - 4 * t + 1) * d0
             + (3 * t2 - 2 * t) * d1) / grid_step
    return eta, slope


class AxleTrackInput:
    """
    The irregularity under each axle, sampled in time as the vehicle runs (streaming).

    ``axle_positions`` (m ahead of the carbody centre, axle 1 first) read one TrackProfile,
    so axle j sees exactly what axle 1 saw ``(s_1 - s_j) / V`` seconds earlier. The speed
    may change between chunks; position is integrated, so the profile under each axle stays
    continuous. Sample times are counted in integers, so chunking never changes a value.

    The profile is generated for unit roughness and scaled by ``sqrt(A)`` (and by the rough
    ``sections``' factor, ``section_map``: positions in m of track from where the carbody
    centre is at the first recorded sample) as a function of position; a change of
    roughness ramps the scale over ``ROUGHNESS_RAMP`` metres of track
    starting ahead of the leading axle, so every axle meets the change at the same place
    and the profile stays continuous.
    """

    ROUGHNESS_RAMP = 20.0      # m

    def __init__(self, profile: TrackProfile, axle_positions: np.ndarray, sample_rate: float,
                 speed: float, roughness: float, start_position: float = 0.0,
                 sections: 'ScaleMap | None' = None):
        if profile.roughness != 1.0:
            raise ValueError('AxleTrackInput needs a unit-roughness TrackProfile')
        self.sections = sections      # rough sections' amplitude factor, by position
        self.profile = profile
        self.axle_positions = np.asarray(axle_positions, dtype=float)
        self.sample_rate = float(sample_rate)
        self._segment_start = 0           # sample index where the current speed began
        self._segment_position = float(start_position)   # carbody centre (m) at that sample
        self._sample = 0                  # index of the next sample
        self.speed = float(speed)
        self.roughness = float(roughness)
        self._scale_at = np.array([-np.inf])            # breakpoints of the scale, m
        self._scale = np.array([np.sqrt(roughness)])

    @property
    def position(self) -> float:
        """Return where the carbody centre is at the next sample, in m."""
        return self._segment_position + (self._sample - self._segment_start) \
            * self.speed / self.sample_rate

    def set_speed(self, speed: float) -> None:
        """Run at ``speed`` (m/s) from the next sample on."""
        self._segment_position = self.position
        self._segment_start = self._sample
        self.speed = float(speed)

    def set_roughness(self, roughness: float) -> None:
        """Track of roughness A (rad*m) from just ahead of the leading axle on."""
        start = self.position + self.axle_positions.max() + self.speed / self.sample_rate
        current = float(np.interp(start, self._scale_at, self._scale))
        keep = self._scale_at < start
        self._scale_at = np.concatenate([self._scale_at[keep],
                                         [start, start + self.ROUGHNESS_RAMP]])
        self._scale = np.concatenate([self._scale[keep], [current, np.sqrt(roughness)]])
        self.roughness = float(roughness)

    def step(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Next ``n`` samples: eta (n, axles) in m and d eta/dt (n, axles) in m/s."""
        k = np.arange(self._sample, self._sample + n) - self._segment_start
        centre = self._segment_position + k * (self.speed / self.sample_rate)
        x = centre[:, None] + self.axle_positions[None, :]
        eta, slope = self.profile.sample(x)
        if len(self._scale) > 1:
            scale = np.interp(x, self._scale_at, self._scale)
            i = np.clip(np.searchsorted(self._scale_at, x) - 1, 0, len(self._scale) - 2)
            gradient = np.where((x > self._scale_at[i]) & (x < self._scale_at[i + 1]),
                                np.diff(self._scale)[i] / np.diff(self._scale_at)[i], 0.0)
            eta, slope = scale * eta, scale * slope + gradient * eta
        else:
            eta, slope = self._scale[0] * eta, self._scale[0] * slope
        if self.sections is not None:
            factor, gradient = self.sections.evaluate(x)
            eta, slope = factor * eta, factor * slope + gradient * eta
        self._sample += n
        behind = self.position + self.axle_positions.min()
        self.profile.forget_before(behind)
        return eta, slope * self.speed


class SeekableTrackProfile(TrackProfile):
    """
    A TrackProfile readable anywhere ahead of its origin, in any order (a route, reversed).

    The same grid, block for block, as ``TrackProfile`` with the same seed and origin (the
    same seeded blocks from the same modal states), so a run against the route reads the
    very track a run along it reads. The modal state at the start of every block reached is
    kept (two numbers a block), so a block is drawn again from its start whenever it is
    needed; the last ``CACHED`` blocks are kept whole. Memory: a few blocks.
    """

    CACHED = 8

    def __init__(self, roughness: float, seed: int, start: float = 0.0,
                 grid_step: float = 0.05, shape: tuple[float, float] = (OMEGA_C, OMEGA_R)):
        super().__init__(roughness, seed, start, grid_step, shape)
        self._checkpoints = [self._modal_state.copy()]    # modal state at block b's start
        self._cache: dict[int, np.ndarray] = {}

    def _block(self, block: int) -> np.ndarray:
        if block in self._cache:
            self._cache[block] = self._cache.pop(block)    # most recently used last
            return self._cache[block]
        while len(self._checkpoints) <= block:
            last = len(self._checkpoints) - 1
            values, end = self._draw_block(last, self._checkpoints[last])
            self._checkpoints.append(end)
        values, _ = self._draw_block(block, self._checkpoints[block])
        self._cache[block] = values
        if len(self._cache) > self.CACHED:
            del self._cache[next(iter(self._cache))]
        return values

    def forget_before(self, position: float) -> None:
        """Nothing to drop: the cache is bounded."""

    def sample(self, positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Irregularity eta (m) and slope d eta/dx (1) at ``positions`` (m), any shape."""
        positions = np.asarray(positions, dtype=float)
        u = (positions - self._origin) / self.grid_step
        index = np.floor(u).astype(np.int64)
        if index.min() < 0:
            raise ValueError('track position requested before the origin of the profile')
        first, last = int(index.min()) // self.BLOCK, (int(index.max()) + 1) // self.BLOCK
        values = np.vstack([self._block(b) for b in range(first, last + 1)])
        return _hermite(values, index - first * self.BLOCK, u - index, self.grid_step)


class ScaleMap:
    """
    A piecewise-linear amplitude factor along the track: value and gradient at positions.

    Breakpoints ``at`` (m, increasing) with ``values`` (1); constant beyond the ends.
    """

    def __init__(self, at: ArrayLike, values: ArrayLike):
        self.at = np.asarray(at, dtype=float)
        self.values = np.asarray(values, dtype=float)
        if len(self.at) != len(self.values) or len(self.at) < 1 or np.any(np.diff(self.at) < 0):
            raise ValueError('ScaleMap: breakpoints must increase, one value each')

    @classmethod
    def constant(cls, value: float) -> 'ScaleMap':
        return cls([0.0], [value])

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Factor and its gradient d/dx (1/m) at positions ``x`` (m), any shape."""
        scale = np.interp(x, self.at, self.values)
        if len(self.at) < 2:
            return scale, np.zeros_like(scale)
        i = np.clip(np.searchsorted(self.at, x) - 1, 0, len(self.at) - 2)
        width = np.diff(self.at)
        slope = np.divide(np.diff(self.values), width, out=np.zeros(len(width)),
                          where=width > 0)
        inside = (x > self.at[i]) & (x < self.at[i + 1])
        return scale, np.where(inside, slope[i], 0.0)

    def changed(self, at: float, direction: int, value: float, ramp: float) -> 'ScaleMap':
        """Return this map behind ``at`` (travelling ``direction``), ramping to ``value`` ahead."""
        current = float(np.interp(at, self.at, self.values))
        if direction > 0:
            keep = self.at < at
            return ScaleMap(np.concatenate([self.at[keep], [at, at + ramp]]),
                            np.concatenate([self.values[keep], [current, value]]))
        keep = self.at > at
        return ScaleMap(np.concatenate([[at - ramp, at], self.at[keep]]),
                        np.concatenate([[value, current], self.values[keep]]))


SECTION_RAMP = 20.0    # m over which a rough section's amplitude factor ramps, outside it


def section_map(sections: Sequence[tuple[float, float, float]]) -> ScaleMap | None:
    """
    Return the amplitude factor of rough sections ``(start, end, factor)`` (m, m, 1), or None.

    A section multiplies the roughness A by ``factor`` (the amplitude by its square root)
    from ``start`` to ``end``, with a linear ramp of the amplitude over ``SECTION_RAMP`` m
    outside each end, so the whole section has the factor. Sections must not overlap
    (ramps included): ValueError.
    """
    if not sections:
        return None
    at, values = [], []
    last = -np.inf
    for start, end, factor in sorted(sections):
        if not (end > start and factor > 0):
            raise ValueError('rough section: end must lie beyond start, factor be positive')
        if start - SECTION_RAMP < last:
            raise ValueError(f'rough sections overlap (with their {SECTION_RAMP:g}-m ramps) '
                             f'at {start:g} m')
        amplitude = float(np.sqrt(factor))
        at += [start - SECTION_RAMP, start, end, end + SECTION_RAMP]
        values += [1.0, amplitude, amplitude, 1.0]
        last = end + SECTION_RAMP
    return ScaleMap(at, values)


class RouteTrackInput:
    """
    The irregularity under each axle of a train moving by ``motion`` (streaming).

    ``motion.at(t)`` gives the carbody centre's route coordinate (m) and speed (m/s) at
    times t (s); ``motion.direction`` (+1/-1) says which way the axles point. Sample k is at
    ``t = (k - preroll) / sample_rate``, counted in integers, so chunking changes no value.
    Each axle reads the profile in space at its own position ``x(t) + direction * s_j``
    (``s_j`` m ahead of the centre); its rate is ``d eta/dx * direction * v(t)``. At a
    standstill the input is constant. The amplitude is ``sqrt(A)`` times the rough
    sections' factor (``section_map``, route coordinates), both as functions of position.
    """

    def __init__(self, profile: SeekableTrackProfile, axle_positions: np.ndarray,
                 sample_rate: float, motion: Any, roughness: float,
                 sections: ScaleMap | None = None, preroll: int = 0):
        if profile.roughness != 1.0:
            raise ValueError('RouteTrackInput needs a unit-roughness profile')
        self.profile = profile
        self.axle_positions = np.asarray(axle_positions, dtype=float)
        self.sample_rate = float(sample_rate)
        self.motion = motion
        self.direction = int(motion.direction)
        self.roughness = float(roughness)
        self.sections = sections
        self._base = ScaleMap.constant(float(np.sqrt(roughness)))
        self._preroll = int(preroll)
        self._sample = 0

    def times(self, k: ArrayLike) -> np.ndarray:
        """Time (s, 0 at the first recorded sample) of samples ``k`` counted from the preroll."""
        return (np.asarray(k, dtype=np.float64) - self._preroll) / self.sample_rate

    @property
    def position(self) -> float:
        """Return the carbody centre's route coordinate at the next sample, in m."""
        return float(self.motion.at(self.times(self._sample))[0])

    @property
    def speed(self) -> float:
        """Return the speed at the next sample, in m/s."""
        return float(self.motion.at(self.times(self._sample))[1])

    def set_roughness(self, roughness: float) -> None:
        """Track of roughness A (rad*m) from just ahead of the leading axle on."""
        lead = self.position + self.direction * (self.axle_positions.max() + 1.0)
        self._base = self._base.changed(lead, self.direction, float(np.sqrt(roughness)),
                                        AxleTrackInput.ROUGHNESS_RAMP)
        self.roughness = float(roughness)

    def step(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Next ``n`` samples: eta (n, axles) m, d eta/dt (n, axles) m/s, speed (n,) m/s."""
        centre, speed = self.motion.at(self.times(np.arange(self._sample, self._sample + n)))
        x = centre[:, None] + self.direction * self.axle_positions[None, :]
        eta, slope = self.profile.sample(x)
        scale, gradient = self._base.evaluate(x)
        if self.sections is not None:
            factor, factor_gradient = self.sections.evaluate(x)
            scale, gradient = scale * factor, gradient * factor + scale * factor_gradient
        self._sample += n
        return scale * eta, (scale * slope + gradient * eta) * (self.direction * speed[:, None]), \
            speed
