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

The sensor is the numeric core's (``src/irb140/core/sensor.c``), in the Python sensor unit and
the native one alike. Its noise comes from the core's own generator (xoshiro256** seeded by
``seed`` through splitmix64, normals by Box–Muller), so a run is reproducible on any machine and
in either unit, and each sample draws the same numbers whatever is measured (three for q, then
three for qd).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from irb140.binding import core
from irb140.errors import IRB140Error

Vec3 = tuple[float, float, float]

#: How the velocity is obtained.
VELOCITY_SOURCES = ("measured", "differenced")

#: Longest delay (samples).
MAX_DELAY_STEPS = core.SENSOR_MAX_DELAY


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
        Seed of the noise generator (0 to 2^64 - 1).
    velocity : {"measured", "differenced"}
        Velocity measured (with ``noise_qd``) or differenced from the measured positions.
    delay_steps : int
        Whole samples of delay (0 to :data:`MAX_DELAY_STEPS`).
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
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value >= 0.0)
            ):
                raise IRB140Error(f"sensor {name} = {value!r}: must be a finite, non-negative number")
        if self.velocity not in VELOCITY_SOURCES:
            raise IRB140Error(f"sensor velocity = {self.velocity!r}: must be one of {', '.join(VELOCITY_SOURCES)}")
        d = self.delay_steps
        if isinstance(d, bool) or not isinstance(d, int) or not 0 <= d <= MAX_DELAY_STEPS:
            raise IRB140Error(
                f"sensor delay_steps = {d!r}: must be a whole number of steps from 0 to {MAX_DELAY_STEPS}"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or not 0 <= self.seed < 2**64:
            raise IRB140Error(f"sensor seed = {self.seed!r}: must be an integer from 0 to 2^64 - 1")

    @property
    def is_ideal(self) -> bool:
        """True when the measurement equals the true state."""
        return (
            self.resolution == 0.0
            and self.noise_q == 0.0
            and self.delay_steps == 0
            and (self.velocity == "measured" and self.noise_qd == 0.0)
        )


def quantise(q: Sequence[float], resolution: float) -> Vec3:
    """Encoder reading ``resolution * round(q / resolution)`` (rad, half to even); unchanged for
    resolution 0."""
    return core.sensor_quantise(resolution, q)


class Sensor:
    """A sensor with its memory (noise generator, previous position, delay line), the numeric
    core's.

    One sample per communication point: :meth:`sample` gives the measurement of the present
    point (reading it again gives the same numbers: the noise is drawn once per point),
    :meth:`commit` ends the point; :meth:`measure` does both.

    Parameters
    ----------
    config : SensorConfig
        What it does.
    dt : float
        Sample time (s), for differencing; :attr:`dt` may change between samples.
    """

    def __init__(self, config: SensorConfig, dt: float) -> None:
        if not (dt > 0.0 and math.isfinite(dt)):
            raise IRB140Error(f"sensor sample time must be positive, got {dt!r}")
        self.config = config
        self.dt = float(dt)
        self._core = core.sensor_config(
            config.resolution,
            config.noise_q,
            config.noise_qd,
            config.seed,
            config.velocity == "differenced",
            config.delay_steps,
        )
        self._memory = core.sensor_start(self._core)

    @property
    def last(self) -> tuple[Vec3, Vec3] | None:
        """The measurement of the last point ended (:meth:`commit`); None before the first."""
        return core.sensor_last(self._memory)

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
        return core.sensor_sample(self._core, self._memory, q, qd, self.dt)

    def commit(self, q: Sequence[float], qd: Sequence[float]) -> None:
        """End the present point with the true state it was sampled at."""
        core.sensor_commit(self._core, self._memory, q, qd, self.dt)

    def measure(self, q: Sequence[float], qd: Sequence[float]) -> tuple[Vec3, Vec3]:
        """Take one sample of the true state and end the point (:meth:`sample` then :meth:`commit`)."""
        out = self.sample(q, qd)
        self.commit(q, qd)
        return out
