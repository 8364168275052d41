"""The plant's uncertainties and their Monte Carlo samples.

An ``[uncertainty]`` table (in the scenario file, or a file of its own) gives, for each knob of
the plant and the sensor unit the controller does not know, a fixed value or a range
``[low, high]`` drawn uniformly; knobs not given keep their defaults (:data:`DEFAULTS`)::

    [uncertainty]
    payload = [0.0, 6.0]        # kg at the tool point (the IRB140's rated payload is 6 kg)
    mass_scale = [0.9, 1.1]     # each link's mass and moments, drawn per link
    inertia_scale = [0.9, 1.1]  # every link together
    coulomb_scale = [0.7, 1.3]  # each joint's Coulomb friction, drawn per joint
    viscous_scale = [0.7, 1.3]  # each joint's viscous friction, drawn per joint
    noise_q = [0.0, 1e-4]       # rad, standard deviation of the encoder noise
    noise_qd = [0.0, 1e-2]      # rad/s, of the velocity noise
    resolution = 5.992e-6       # rad, encoder quantisation (2 pi / 2^20); 0: none

Sample ``i`` of seed ``k`` is drawn from its own generator, ``SeedSequence(k, spawn_key=(i,))``:
the same seed gives the same samples in any order, on any number of workers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from irb140.errors import StudyError
from irb140.model.parameters import COULOMB, VISCOUS

#: Knob -> (default, lowest allowed); the module's docstring gives each knob's unit and whether
#: it is drawn per joint or link.
KNOBS: dict[str, tuple[object, float]] = {
    "payload": ((0.0, 6.0), 0.0),
    "mass_scale": ((0.9, 1.1), 1e-6),
    "inertia_scale": ((0.9, 1.1), 1e-6),
    "coulomb_scale": ((0.7, 1.3), 0.0),
    "viscous_scale": ((0.7, 1.3), 0.0),
    "noise_q": ((0.0, 1e-4), 0.0),
    "noise_qd": ((0.0, 1e-2), 0.0),
    "resolution": (2.0 * math.pi / 2**20, 0.0),
}
DEFAULTS = {name: spec[0] for name, spec in KNOBS.items()}


@dataclass(frozen=True)
class Uncertainty:
    """Each knob as a range ``(low, high)`` (equal ends: fixed)."""

    ranges: tuple[tuple[str, float, float], ...]

    def range(self, name: str) -> tuple[float, float]:
        """The ``(low, high)`` range of a knob.

        Raises
        ------
        StudyError
            For a knob this uncertainty does not have.
        """
        for knob, lo, hi in self.ranges:
            if knob == name:
                return lo, hi
        raise StudyError(f"uncertainty has no knob {name!r} (knobs: {', '.join(k for k, _, _ in self.ranges)})")

    def as_dict(self) -> dict:
        """``{knob: [low, high]}`` (JSON-ready)."""
        return {knob: [lo, hi] for knob, lo, hi in self.ranges}


def _range(name: str, value, field: str) -> tuple[float, float]:
    lowest = KNOBS[name][1]
    if isinstance(value, bool) or not isinstance(value, (int, float, list)):
        raise StudyError(f"{field}.{name} = {value!r}: expected a number or a range [low, high]")
    if isinstance(value, list):
        if len(value) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
            raise StudyError(f"{field}.{name} = {value!r}: a range is two numbers [low, high]")
        lo, hi = float(value[0]), float(value[1])
    else:
        lo = hi = float(value)
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise StudyError(f"{field}.{name} = {value!r}: must be finite")
    if lo > hi:
        raise StudyError(f"{field}.{name} = {value!r}: low must not exceed high")
    if lo < lowest:
        raise StudyError(f"{field}.{name} = {value!r}: must be at least {lowest:g}")
    return lo, hi


def parse_uncertainty(table: dict | None, field: str = "uncertainty") -> Uncertainty:
    """Validate an ``[uncertainty]`` table (missing knobs take :data:`DEFAULTS`).

    Raises
    ------
    StudyError
        Naming the knob and the value.
    """
    table = {} if table is None else table
    if not isinstance(table, dict):
        raise StudyError(f"{field} = {table!r}: must be a table")
    for key in table:
        if key not in KNOBS:
            raise StudyError(f"{field}.{key} = {table[key]!r}: unknown knob (knobs: {', '.join(KNOBS)})")
    ranges = []
    for name, (default, _) in KNOBS.items():
        value = table.get(name, list(default) if isinstance(default, tuple) else default)
        ranges.append((name, *_range(name, value, field)))
    return Uncertainty(tuple(ranges))


@dataclass(frozen=True)
class Sample:
    """One draw of the plant and sensor the controller does not know.

    Attributes
    ----------
    index : int
    payload : float
        kg.
    mass_scale : tuple of 3 float
    inertia_scale : float
    coulomb, viscous : tuple of 3 float
        The plant's friction coefficients (N m, N m s/rad).
    noise_q, noise_qd, resolution : float
        rad, rad/s, rad.
    sensor_seed : int
        The sensor unit's noise seed.
    """

    index: int
    payload: float
    mass_scale: tuple[float, float, float]
    inertia_scale: float
    coulomb: tuple[float, float, float]
    viscous: tuple[float, float, float]
    noise_q: float
    noise_qd: float
    resolution: float
    sensor_seed: int

    @property
    def sensed(self) -> bool:
        """Whether the sample has a sensor unit (quantisation or noise)."""
        return self.noise_q > 0.0 or self.noise_qd > 0.0 or self.resolution > 0.0

    def overrides(self) -> tuple[tuple[str, str, str], ...]:
        """The sample as ``--set UNIT.NAME=VALUE`` overrides (Reals written with ``repr``)."""
        out = [("plant", "payload", repr(self.payload)), ("plant", "inertia_scale", repr(self.inertia_scale))]
        out += [("plant", f"mass_scale{i + 1}", repr(v)) for i, v in enumerate(self.mass_scale)]
        out += [("plant", f"coulomb{i + 1}", repr(v)) for i, v in enumerate(self.coulomb)]
        out += [("plant", f"viscous{i + 1}", repr(v)) for i, v in enumerate(self.viscous)]
        if self.sensed:
            out += [
                ("sensor", "resolution", repr(self.resolution)),
                ("sensor", "noise_q", repr(self.noise_q)),
                ("sensor", "noise_qd", repr(self.noise_qd)),
                ("sensor", "seed", str(self.sensor_seed)),
            ]
        return tuple(out)

    def as_row(self) -> dict:
        """The sample's values, one column each (JSON- and CSV-ready)."""
        row = {"sample": self.index, "payload_kg": self.payload, "inertia_scale": self.inertia_scale}
        row |= {f"mass_scale{i + 1}": v for i, v in enumerate(self.mass_scale)}
        row |= {f"coulomb{i + 1}_Nm": v for i, v in enumerate(self.coulomb)}
        row |= {f"viscous{i + 1}_Nms": v for i, v in enumerate(self.viscous)}
        row |= {
            "noise_q_rad": self.noise_q,
            "noise_qd_rad_s": self.noise_qd,
            "resolution_rad": self.resolution,
            "sensor_seed": self.sensor_seed,
        }
        return row


def draw(uncertainty: Uncertainty, seed: int, index: int) -> Sample:
    """Sample ``index`` of the study seeded ``seed`` (the same in any order and on any worker)."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))

    def uniform(name: str, n: int | None = None):
        lo, hi = uncertainty.range(name)
        values = rng.uniform(lo, hi, size=n if n else 1)  # drawn even when fixed: the stream stays aligned
        return tuple(float(v) for v in values) if n else float(values[0])

    payload = uniform("payload")
    mass = uniform("mass_scale", 3)
    inertia = uniform("inertia_scale")
    coulomb = tuple(c * s for c, s in zip(COULOMB, uniform("coulomb_scale", 3)))
    viscous = tuple(c * s for c, s in zip(VISCOUS, uniform("viscous_scale", 3)))
    noise_q = uniform("noise_q")
    noise_qd = uniform("noise_qd")
    resolution = uniform("resolution")
    sensor_seed = int(rng.integers(0, 2**31 - 1))
    return Sample(
        index,
        payload,
        mass,
        inertia,
        coulomb,
        viscous,
        noise_q,
        noise_qd,
        resolution,  # type: ignore[arg-type]
        sensor_seed,
    )


def draw_all(uncertainty: Uncertainty, seed: int, samples: int) -> list[Sample]:
    """Samples ``0 .. samples - 1``."""
    return [draw(uncertainty, seed, i) for i in range(samples)]
