"""Joint sensing: encoder quantisation, Gaussian noise, velocity by differencing, delay.

The plant's state is exact; a real controller sees it through encoders. A
:class:`Sensor` turns the true ``(q, qd)`` of each 4 ms sample into a
measurement:

* positions quantised to the encoder's ``resolution`` (rad; mid-tread,
  ``resolution * round(q / resolution)``), then Gaussian noise of standard
  deviation ``noise_q`` (rad);
* velocities either measured (the true ``qd`` plus Gaussian noise of standard
  deviation ``noise_qd``, rad/s) or differenced from the measured positions,
  ``(q_k - q_{k-1}) / dt`` (then ``noise_qd`` is not used: the position noise
  and the quantisation are what the difference amplifies);
* the whole measurement delayed by ``delay_steps`` samples (the first samples
  repeat the first measurement).

The noise comes from a :class:`numpy.random.Generator` seeded by ``seed``, so
a run is reproducible, and each sample draws the same numbers whatever is
measured (three for q, then three for qd).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from irb140.errors import IRB140Error

Vec3 = tuple[float, float, float]

#: How the velocity is obtained.
VELOCITY_SOURCES = ("measured", "differenced")


@dataclass(frozen=True)
class SensorConfig:
    """What the sensor does.

    Attributes
    ----------
    resolution : float
        Encoder quantisation step (rad); 0 for none.
    noise_q : float
        Standard deviation of the position noise (rad).
    noise_qd : float
        Standard deviation of the velocity noise (rad/s), for ``velocity = "measured"``.
    seed : int
        Seed of the noise generator.
    velocity : {"measured", "differenced"}
        Velocity measured (with ``noise_qd``) or differenced from the measured positions.
    delay_steps : int
        Whole samples of delay (>= 0).
    """

    resolution: float = 0.0
    noise_q: float = 0.0
    noise_qd: float = 0.0
    seed: int = 0
    velocity: str = "measured"
    delay_steps: int = 0

    def __post_init__(self) -> None:
        for name in ("resolution", "noise_q", "noise_qd"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value >= 0.0):
                raise IRB140Error(f"sensor {name} = {value!r}: must be a finite, non-negative number")
        if self.velocity not in VELOCITY_SOURCES:
            raise IRB140Error(f"sensor velocity = {self.velocity!r}: must be one of {', '.join(VELOCITY_SOURCES)}")
        if isinstance(self.delay_steps, bool) or not isinstance(self.delay_steps, int) or self.delay_steps < 0:
            raise IRB140Error(f"sensor delay_steps = {self.delay_steps!r}: must be a whole number of steps >= 0")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise IRB140Error(f"sensor seed = {self.seed!r}: must be a non-negative integer")

    @property
    def is_ideal(self) -> bool:
        """True when the measurement equals the true state."""
        return (
            self.resolution == 0.0 and self.noise_q == 0.0 and self.delay_steps == 0
            and (self.velocity == "measured" and self.noise_qd == 0.0)
        )


def quantise(q: Sequence[float], resolution: float) -> Vec3:
    """Encoder reading ``resolution * round(q / resolution)`` (rad); unchanged for resolution 0."""
    if resolution == 0.0:
        return (float(q[0]), float(q[1]), float(q[2]))
    return tuple(resolution * round(float(v) / resolution) for v in q)  # type: ignore[return-value]


class Sensor:
    """A sensor with its memory (noise generator, previous position, delay line).

    One sample per communication point: :meth:`sample` gives the measurement of the present
    point (reading it again gives the same numbers: the noise is drawn once per point),
    :meth:`commit` ends the point; :meth:`measure` does both.

    Parameters
    ----------
    config : SensorConfig
        What it does.
    dt : float
        Sample time (s), for differencing.
    """

    def __init__(self, config: SensorConfig, dt: float) -> None:
        if not (dt > 0.0 and math.isfinite(dt)):
            raise IRB140Error(f"sensor sample time must be positive, got {dt!r}")
        self.config = config
        self.dt = float(dt)
        self._rng = np.random.default_rng(config.seed)
        self._previous: Vec3 | None = None
        self._line: deque[tuple[Vec3, Vec3]] = deque(maxlen=max(config.delay_steps, 1))
        self._noise: tuple[list[float], list[float]] | None = None
        #: The measurement of the last point ended (:meth:`commit`); None before the first.
        self.last: tuple[Vec3, Vec3] | None = None

    def _current(self, q: Sequence[float], qd: Sequence[float]) -> tuple[Vec3, Vec3]:
        cfg = self.config
        if self._noise is None:
            # As Python floats: the measurement's arithmetic (and every unit downstream) stays off
            # numpy scalars, which are several times slower one by one.
            self._noise = (self._rng.standard_normal(3).tolist(), self._rng.standard_normal(3).tolist())
        nq, nqd = self._noise
        qm = quantise(q, cfg.resolution)
        qm = (qm[0] + cfg.noise_q * nq[0], qm[1] + cfg.noise_q * nq[1], qm[2] + cfg.noise_q * nq[2])
        if cfg.velocity == "measured":
            qdm = (float(qd[0]) + cfg.noise_qd * nqd[0], float(qd[1]) + cfg.noise_qd * nqd[1],
                   float(qd[2]) + cfg.noise_qd * nqd[2])
        else:
            prev = self._previous if self._previous is not None else qm
            qdm = ((qm[0] - prev[0]) / self.dt, (qm[1] - prev[1]) / self.dt, (qm[2] - prev[2]) / self.dt)
        return qm, qdm  # type: ignore[return-value]

    def sample(self, q: Sequence[float], qd: Sequence[float]) -> tuple[Vec3, Vec3]:
        """The measurement shown at the present point, without ending it.

        Parameters
        ----------
        q : sequence of 3 float
            True joint angles (rad).
        qd : sequence of 3 float
            True joint velocities (rad/s).

        Returns
        -------
        q_meas : tuple of 3 float
            Measured angles (rad), delayed by ``delay_steps``.
        qd_meas : tuple of 3 float
            Measured velocities (rad/s), delayed likewise.
        """
        now = self._current(q, qd)
        d = self.config.delay_steps
        if d == 0:
            return now
        history = list(self._line) + [now]
        return history[-(d + 1)] if len(history) > d else history[0]

    def commit(self, q: Sequence[float], qd: Sequence[float]) -> None:
        """End the present point with the true state it was sampled at."""
        self.last = self.sample(q, qd)
        now = self._current(q, qd)
        if self.config.delay_steps:
            self._line.append(now)
        self._previous = now[0]
        self._noise = None

    def measure(self, q: Sequence[float], qd: Sequence[float]) -> tuple[Vec3, Vec3]:
        """Take one sample of the true state and end the point (:meth:`sample` then :meth:`commit`)."""
        out = self.sample(q, qd)
        self.commit(q, qd)
        return out
