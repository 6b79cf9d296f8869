"""A scene: what a simulation contains, as frozen dataclasses validated once.

Built from a TOML file (`Scene.from_toml`), a dict (`Scene.from_dict`) or
Python keywords (`Scene(...)`). Every check raises `SceneError` with a
one-line message naming the key (dotted path, e.g. `tank.length`).
"""
from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SceneError
from .kernels import KERNEL_IDS
from .porous import Porous
from .regions import Region
from .schemes import DEFAULT_SCHEME, Scheme, get_scheme
from .timestep import choose_dt
from .wave_maker import THEORIES

# h/dx: below 1.0 the kernel sees too few neighbours; at 2.0 the dam-break surge tip went through the
# floor (docs/validation.md#dam_break).
H_FACTOR_RANGE = (1.0, 1.8)
# Courant number: below 0.1 the per-step error of the approximate projection adds up (the dam break
# gains kinetic energy; docs/validation.md#dam_break).
COURANT_RANGE = (0.1, 0.5)
WAVE_MAKERS = ("solitary",)
DAMPING_PROFILES = ("smooth", "paper")
GAUGE_METHODS = ("column", "nearest_surface")


def _one_of(value, choices, key: str) -> None:
    if value not in choices:
        raise SceneError(f"{key}: must be one of {choices}, got {value!r}")


def _positive(value: float, key: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise SceneError(f"{key}: must be a positive number, got {value!r}")


def _finite(value: float, key: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value)):
        raise SceneError(f"{key}: must be a finite number, got {value!r}")


def _in_range(value: float, low: float, high: float, key: str, *, open_low: bool = False) -> None:
    ok = (low < value if open_low else low <= value) and value <= high
    if not (math.isfinite(value) and ok):
        bracket = "(" if open_low else "["
        raise SceneError(f"{key}: must be in {bracket}{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class FloorPiece:
    """A horizontal piece of the floor at height z, from the end of the piece before it (or the tank's
    start) to x_max. Pieces at different heights meet in a vertical step."""

    x_max: float
    z: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x_max) and math.isfinite(self.z)):
            raise SceneError(f"tank.floor: x_max and z must be finite numbers, got {self.x_max!r}, {self.z!r}")


@dataclass(frozen=True)
class Tank:
    """A tank [x_min, x_min + length] x [floor, height]: a floor, walls left and right, open top.

    floor: horizontal pieces at different heights (empty: a flat floor at z = 0); the last one ends at
    the tank's end. periodic: no side walls; what leaves at the end comes back at the start (a channel).
    lid: a wall at z = height as well (a closed channel or box).
    """

    length: float
    height: float
    periodic: bool = False
    lid: bool = False
    x_min: float = 0.0  # where the tank starts [m]
    floor: tuple[FloorPiece, ...] = ()

    def __post_init__(self) -> None:
        _positive(self.length, "tank.length")
        _positive(self.height, "tank.height")
        if not math.isfinite(self.x_min):
            raise SceneError(f"tank.x_min: must be a finite number, got {self.x_min!r}")
        if self.periodic and self.x_min != 0.0:
            raise SceneError(f"tank.x_min: a periodic tank starts at 0, got {self.x_min!r}")
        ends = [self.x_min] + [piece.x_max for piece in self.floor]
        for k, piece in enumerate(self.floor):
            if not piece.x_max > ends[k]:
                raise SceneError(f"tank.floor[{k}].x_max: {piece.x_max} must exceed where the piece starts ({ends[k]})")
            if not piece.z < self.height:
                raise SceneError(f"tank.floor[{k}].z: {piece.z} must be below the tank height ({self.height})")
        if self.floor and abs(self.floor[-1].x_max - self.x_max) > 1e-9 * max(1.0, abs(self.x_max)):
            raise SceneError(f"tank.floor[{len(self.floor) - 1}].x_max: the last piece must end at the tank's end "
                             f"({self.x_max}), got {self.floor[-1].x_max}")
        if self.periodic and len({piece.z for piece in self.floor}) > 1:
            raise SceneError("tank.floor: a periodic tank needs a flat floor")

    @property
    def x_max(self) -> float:
        return self.x_min + self.length

    @property
    def floor_pieces(self) -> tuple[FloorPiece, ...]:
        return self.floor or (FloorPiece(self.x_max, 0.0),)

    @property
    def bottom(self) -> float:
        """The lowest floor height [m]."""
        return min(piece.z for piece in self.floor_pieces)

    def floor_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(ends, heights) of the floor pieces: the floor at x is heights[k], k the first piece whose end is at or
        beyond x (the last beyond the tank)."""
        pieces = self.floor_pieces
        return np.array([piece.x_max for piece in pieces]), np.array([piece.z for piece in pieces])

    def floor_at(self, x) -> Any:
        """Floor height at x (array or number); at a step, the piece that ends there (`floor_table`)."""
        ends, heights = self.floor_table()
        k = np.clip(np.searchsorted(ends, np.asarray(x, dtype=float), side="left"), 0, len(ends) - 1)
        return heights[k]


@dataclass(frozen=True)
class FluidBlock:
    """A rectangle of fluid, filled with particles on a lattice of spacing dx."""

    x_min: float
    x_max: float
    z_min: float
    z_max: float

    def __post_init__(self) -> None:
        if not self.x_max > self.x_min:
            raise SceneError(f"fluid.x_max: must exceed fluid.x_min ({self.x_max} <= {self.x_min})")
        if not self.z_max > self.z_min:
            raise SceneError(f"fluid.z_max: must exceed fluid.z_min ({self.z_max} <= {self.z_min})")


@dataclass(frozen=True)
class Physics:
    rho0: float = 1000.0  # reference density [kg/m^3]
    nu: float = 1.0e-6  # kinematic viscosity [m^2/s]
    gravity: float = 9.81  # acting in -z [m/s^2]
    body_force: float = 0.0  # acceleration along +x [m/s^2], e.g. to drive a periodic channel

    def __post_init__(self) -> None:
        _positive(self.rho0, "physics.rho0")
        _positive(self.nu, "physics.nu")
        if not (math.isfinite(self.gravity) and self.gravity >= 0):
            raise SceneError(f"physics.gravity: must be >= 0, got {self.gravity!r}")
        if not math.isfinite(self.body_force):
            raise SceneError(f"physics.body_force: must be a finite number, got {self.body_force!r}")


@dataclass(frozen=True)
class Solver:
    """Overrides of the scheme's tuning values (`schemes.TUNING_DOC`); None keeps the scheme's value. A value
    the scene's scheme does not read is refused (`schemes.Scheme.tuned`)."""

    ksp_rtol: float | None = None
    correction_rtol: float | None = None
    correction_max_it: int | None = None
    ksp_max_it: int | None = None
    amg_reuse: int | None = None
    free_surface_ratio: float | None = None
    density_relaxation: float | None = None
    noise_damping: float | None = None
    shifting_coefficient: float | None = None
    shifting_max_fraction: float | None = None
    noise_filter: float | None = None
    skin_correction: float | None = None

    def overrides(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if getattr(self, f.name) is not None}


@dataclass(frozen=True)
class Output:
    interval: float = 0.05  # simulated seconds between particle snapshots; 0 = start and end only
    directory: str = ""  # empty: out/<scene name>
    checkpoint_interval: float = 0.0  # simulated seconds between checkpoints (`checkpoint.py`); 0 = none
    checkpoint_wall: float = 0.0  # wall-clock seconds between checkpoints; 0 = none

    def __post_init__(self) -> None:
        for key in ("interval", "checkpoint_interval", "checkpoint_wall"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value >= 0):
                raise SceneError(f"output.{key}: must be >= 0, got {value!r}")


@dataclass(frozen=True)
class WaveMaker:
    """A piston at the left end of the tank (x = 0) making one solitary wave (`wave_maker.py`).

    The depth is the still-water level at the piston (the top of the fluid block there)."""

    amplitude: float  # A [m]
    kind: str = "solitary"
    theory: str = "boussinesq"  # the paper's (Goring) trajectory; "rayleigh": Guizien & Barthelemy (2002);
    # "grimshaw": the third-order wave (wave_maker.py)

    def __post_init__(self) -> None:
        _positive(self.amplitude, "wave_maker.amplitude")
        _one_of(self.kind, WAVE_MAKERS, "wave_maker.kind")
        _one_of(self.theory, THEORIES, "wave_maker.theory")


@dataclass(frozen=True)
class Damping:
    """A damping zone at the downstream end of the tank, `length` long (`damping.py`).

    profile "paper": u *= 1 - exp(-beta (L - (x - x0))) every step (Eq. 25-26, beta in 1/m);
    profile "smooth": du/dt = -sigma(x) u with sigma rising as s^2 from 0 at the zone start to
    `beta` sqrt(g / d) at the end wall (s = (x - x0) / L), integrated exactly over a step."""

    length: float
    beta: float = 2.0
    profile: str = "smooth"

    def __post_init__(self) -> None:
        _positive(self.length, "damping.length")
        _positive(self.beta, "damping.beta")
        _one_of(self.profile, DAMPING_PROFILES, "damping.profile")


@dataclass(frozen=True)
class Absorber:
    """The right end wall as an absorbing piston (`absorber.py`): it moves with the depth-mean velocity
    sqrt(g/d) eta of a long wave leaving the tank, so the wave and its mass go out through it.
    `room`: how far the wall may move in +x beyond the tank length [m]."""

    room: float

    def __post_init__(self) -> None:
        _positive(self.room, "absorber.room")


@dataclass(frozen=True)
class Gauge:
    """Free-surface elevation eta(t) above the still-water level at x (`instruments.py`)."""

    name: str
    x: float
    method: str = "column"  # kernel-integrated water column; or "nearest_surface" (the paper's)

    def __post_init__(self) -> None:
        _name(self.name, "gauge")
        _one_of(self.method, GAUGE_METHODS, f"gauge {self.name}: method")


@dataclass(frozen=True)
class Probe:
    """Pressure and dynamic pressure at the point (x, z)."""

    name: str
    x: float
    z: float

    def __post_init__(self) -> None:
        _name(self.name, "probe")


@dataclass(frozen=True)
class Profile:
    """u(z) and w(z) along the vertical line at x, at the requested times, `points` points from z_min to z_max
    (z_max < 0: the tank height)."""

    name: str
    x: float
    times: tuple[float, ...]
    points: int = 40
    z_min: float = 0.0
    z_max: float = -1.0

    def __post_init__(self) -> None:
        _name(self.name, "profile")
        if not self.times or any(not (math.isfinite(t) and t >= 0) for t in self.times):
            raise SceneError(f"profile {self.name}: times must be a non-empty list of times >= 0")
        if not (isinstance(self.points, int) and 2 <= self.points <= 10000):
            raise SceneError(f"profile {self.name}: points must be an integer in [2, 10000], got {self.points!r}")


@dataclass(frozen=True)
class Crest:
    """Crest tracker: the largest elevation along [x_min, x_max] (x_max < 0: the tank length) and where it is."""

    x_min: float = 0.0
    x_max: float = -1.0


@dataclass(frozen=True)
class Clock:
    """The case clock, on which profile times are given: it reads `time` when the crest (the largest column
    elevation over the run at x = crest_at) passes x = crest_at, as measured in the run. A laboratory's
    clock has an origin of its own; this ties it to an event of the wave instead of to the piston's start."""

    crest_at: float
    time: float = 0.0

    def __post_init__(self) -> None:
        _finite(self.crest_at, "instruments.clock.crest_at")
        _finite(self.time, "instruments.clock.time")


@dataclass(frozen=True)
class Window:
    """A close-up: the particles inside the box (position, velocity, pressure, kind) recorded every `interval`
    of simulated time from t_min to t_max (None: the end), for pictures of the flow around a structure."""

    name: str
    x_min: float
    x_max: float
    z_min: float
    z_max: float
    interval: float = 0.05
    t_min: float = 0.0
    t_max: float | None = None

    def __post_init__(self) -> None:
        _name(self.name, "window")
        _positive(self.interval, f"window {self.name}: interval")
        if not (self.x_min < self.x_max and self.z_min < self.z_max):
            raise SceneError(f"window {self.name}: the box x[{self.x_min}, {self.x_max}] z[{self.z_min}, {self.z_max}] "
                             f"is empty")
        if self.t_max is not None and not self.t_max > self.t_min:
            raise SceneError(f"window {self.name}: t_max ({self.t_max}) must be after t_min ({self.t_min})")


@dataclass(frozen=True)
class Transmission:
    """Transmission and reflection by a structure at x = `structure_x` (`wave_coefficients.py`): the incident
    and the reflected wave are told apart in time at the upstream gauge `incident`; the transmitted wave is
    read at the downstream gauge `transmitted`."""

    incident: str
    transmitted: str
    structure_x: float

    def __post_init__(self) -> None:
        _finite(self.structure_x, "instruments.transmission.structure_x")


@dataclass(frozen=True)
class Instruments:
    """What is measured, every `interval` seconds of simulated time (0: every step)."""

    interval: float = 0.0
    gauges: tuple[Gauge, ...] = ()
    probes: tuple[Probe, ...] = ()
    profiles: tuple[Profile, ...] = ()
    crest: Crest | None = None
    clock: Clock | None = None
    windows: tuple[Window, ...] = ()
    transmission: Transmission | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.interval) and self.interval >= 0):
            raise SceneError(f"instruments.interval: must be >= 0, got {self.interval!r}")
        names = [i.name for i in (*self.gauges, *self.probes, *self.profiles, *self.windows)]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise SceneError(f"instruments: names must be unique, repeated: {', '.join(repeated)}")
        if self.transmission is not None:
            gauges = {g.name: g.method for g in self.gauges}
            for key in ("incident", "transmitted"):
                name = getattr(self.transmission, key)
                if name not in gauges:
                    raise SceneError(f"instruments.transmission.{key}: no gauge named {name!r}")
                if gauges[name] != "column":  # the paper's gauge reads NaN before the first step and is noisy
                    raise SceneError(f"instruments.transmission.{key}: gauge {name!r} must use the column method")

    @property
    def empty(self) -> bool:
        return not (self.gauges or self.probes or self.profiles or self.crest or self.windows)


def _name(value: str, what: str) -> None:
    if not (isinstance(value, str) and value and value.replace("_", "").replace("-", "").isalnum()):
        raise SceneError(f"{what} name: must be letters, digits, '_' or '-', got {value!r}")


@dataclass(frozen=True)
class Scene:
    """Everything one simulation needs. Lengths in m, times in s."""

    name: str
    dx: float  # particle spacing
    t_end: float
    tank: Tank
    fluid: tuple[FluidBlock, ...] = ()  # rectangles of water
    water_level: float | None = None  # still-water level [m]: water everywhere below it that is not solid
    blocks: tuple[Region, ...] = ()  # solid blocks on or above the floor
    porous: Porous = field(default_factory=Porous)  # porous zones (`porous.py`); they may overlap the water
    h_factor: float = 1.3  # h / dx
    kernel: str = "cubic_spline"
    courant: float = 0.2  # dt <= courant * h / max|u|
    dt_max: float = 0.01
    physics: Physics = field(default_factory=Physics)
    # The numerical scheme, by name (`schemes.SCHEMES`); a `schemes.Scheme` for a study of variants.
    scheme: str | Scheme = DEFAULT_SCHEME
    solver: Solver = field(default_factory=Solver)
    output: Output = field(default_factory=Output)
    wave_maker: WaveMaker | None = None
    damping: Damping | None = None
    absorber: Absorber | None = None
    instruments: Instruments = field(default_factory=Instruments)

    def __post_init__(self) -> None:
        if not (isinstance(self.name, str) and self.name):
            raise SceneError(f"name: must be a non-empty string, got {self.name!r}")
        _positive(self.dx, "dx")
        _positive(self.t_end, "t_end")
        _positive(self.dt_max, "dt_max")
        _in_range(self.h_factor, *H_FACTOR_RANGE, "h_factor")
        _in_range(self.courant, *COURANT_RANGE, "courant")
        if self.kernel not in KERNEL_IDS:
            raise SceneError(f"kernel: must be one of {sorted(KERNEL_IDS)}, got {self.kernel!r}")
        if not self.fluid and self.water_level is None:
            raise SceneError("fluid: a scene needs at least one fluid block or a water_level")
        tank = self.tank
        box = f"[{tank.x_min}, {tank.x_max}] x [{tank.bottom}, {tank.height}]"
        for k, block in enumerate(self.fluid):
            if not self._inside_tank(block.x_min, block.x_max, block.z_min, block.z_max):
                raise SceneError(
                    f"fluid[{k}]: block x[{block.x_min}, {block.x_max}] z[{block.z_min}, {block.z_max}] "
                    f"lies outside the tank {box}")
            for name, size in (("x", block.x_max - block.x_min), ("z", block.z_max - block.z_min)):
                if size < self.dx * (1 - 1e-9):
                    raise SceneError(f"fluid[{k}]: extent in {name} ({size}) is smaller than dx ({self.dx})")
        if self.water_level is not None and not (math.isfinite(self.water_level)
                                                 and tank.bottom < self.water_level <= tank.height):
            raise SceneError(f"water_level: {self.water_level!r} must lie above the lowest floor ({tank.bottom}) and "
                             f"not above the tank height ({tank.height})")
        for key, regions in (("blocks", self.blocks), ("porous.zones", self.porous.zones)):
            for k, region in enumerate(regions):
                if not self._inside_tank(*region.bounds()):
                    x0, x1, z0, z1 = region.bounds()
                    raise SceneError(f"{key}[{k}]: the region x[{x0:.6g}, {x1:.6g}] z[{z0:.6g}, {z1:.6g}] lies outside "
                                     f"the tank {box}")
        self.porous.check_overlaps(0.5 * self.dx)
        physics = self.physics
        self.porous.check_stiffness(choose_dt(0.0, self.h, self.courant, math.hypot(physics.gravity, physics.body_force),
                                              physics.nu, self.dt_max), physics.nu)
        if self.dx > min(self.tank.length, self.tank.height - self.tank.bottom) / 4:
            raise SceneError(f"dx: {self.dx} is too coarse for a tank of {self.tank.length} x {self.tank.height}")
        self.numerics  # noqa: B018 - the scheme exists and reads every tuning value the scene sets
        self._check_flume()
        self._check_instruments()

    @property
    def numerics(self) -> Scheme:
        """The scene's scheme with its `[solver]` tuning values applied."""
        base = self.scheme if isinstance(self.scheme, Scheme) else get_scheme(self.scheme)
        return base.tuned(self.solver.overrides())

    def _inside_tank(self, x0: float, x1: float, z0: float, z1: float) -> bool:
        tank, tol = self.tank, 1e-9 * max(1.0, abs(self.tank.x_min), abs(self.tank.x_max))
        return tank.x_min - tol <= x0 and x1 <= tank.x_max + tol and tank.bottom - tol <= z0 and z1 <= tank.height + tol

    @property
    def still_level(self) -> float:
        """The still-water surface at the left end of the tank (at the wave maker) [m]: the water level, or the
        top of the fluid blocks that start there."""
        if self.water_level is not None:
            return self.water_level
        at_left = [b for b in self.fluid if b.x_min <= self.tank.x_min + 0.5 * self.dx]
        return max((b.z_max for b in at_left), default=max(b.z_max for b in self.fluid))

    @property
    def still_water_depth(self) -> float:
        """The still-water depth at the left end of the tank (the wave maker's d) [m]."""
        return self.still_level - float(self.tank.floor_at(self.tank.x_min))

    def damping_start(self) -> float:
        """x where the damping zone begins (the tank's end without one) [m]."""
        return self.tank.x_max - self.damping.length if self.damping else self.tank.x_max

    def paddle(self):
        """The `wave_maker.SolitaryPaddle` of the scene, or None."""
        if self.wave_maker is None:
            return None
        from .wave_maker import SolitaryPaddle
        return SolitaryPaddle(self.wave_maker.amplitude, self.still_water_depth, self.physics.gravity,
                              self.wave_maker.theory)

    def _check_flume(self) -> None:
        tank = self.tank
        if (self.wave_maker or self.damping or self.absorber) and tank.periodic:
            raise SceneError("wave_maker/damping/absorber: a periodic tank has no ends for a piston or a damping zone")
        if self.damping and not self.damping.length < tank.length:
            raise SceneError(f"damping.length: {self.damping.length} must be shorter than the tank ({tank.length})")
        if self.wave_maker is None:
            return
        from .wave_maker import MAX_AMPLITUDE_RATIO
        depth = self.still_water_depth
        floor = float(tank.floor_at(tank.x_min))
        if self.water_level is None and not any(b.x_min <= tank.x_min + 0.5 * self.dx and b.z_min <= floor + 0.5 * self.dx
                                                for b in self.fluid):
            raise SceneError(f"wave_maker: needs water against the piston (a fluid block from x = {tank.x_min}, "
                             f"z = {floor}, or a water_level)")
        ratio = self.wave_maker.amplitude / depth
        if ratio > MAX_AMPLITUDE_RATIO:
            raise SceneError(f"wave_maker.amplitude: A/d = {ratio:.3g} (A = {self.wave_maker.amplitude}, still depth "
                             f"{depth}) is above {MAX_AMPLITUDE_RATIO}, beyond the piston's solitary-wave theories")
        stroke = self.paddle().stroke
        room = self.damping_start() - tank.x_min
        if stroke >= room:
            raise SceneError(f"wave_maker.amplitude: the piston stroke = {stroke:.4g} m is longer than the "
                             f"{room:.4g} m of tank in front of the piston (before any damping zone)")
        if self.still_level + 2.0 * self.wave_maker.amplitude > tank.height:
            raise SceneError(f"tank.height: {tank.height} m leaves no room above the crest (d + 2A = "
                             f"{depth + 2.0 * self.wave_maker.amplitude:.4g} m)")

    def _check_instruments(self) -> None:
        tank, ins = self.tank, self.instruments
        x0, x1, z0, z1 = tank.x_min, tank.x_max, tank.bottom, tank.height
        box = f"[{x0}, {x1}] x [{z0}, {z1}]"
        for g in ins.gauges:
            if not x0 <= g.x <= x1:
                raise SceneError(f"gauge {g.name}: x = {g.x} lies outside the tank [{x0}, {x1}]")
        for pr in ins.probes:
            if not (x0 <= pr.x <= x1 and z0 <= pr.z <= z1):
                raise SceneError(f"probe {pr.name}: ({pr.x}, {pr.z}) lies outside the tank {box}")
        for pf in ins.profiles:
            z_max = z1 if pf.z_max < 0 else pf.z_max
            if not (x0 <= pf.x <= x1 and z0 <= pf.z_min < z_max <= z1):
                raise SceneError(f"profile {pf.name}: the line x = {pf.x}, z in [{pf.z_min}, {z_max}] is not inside "
                                 f"the tank {box}")
        if ins.clock is not None and not x0 <= ins.clock.crest_at <= x1:
            raise SceneError(f"instruments.clock.crest_at: x = {ins.clock.crest_at} lies outside the tank [{x0}, {x1}]")
        for wd in ins.windows:
            if not self._inside_tank(wd.x_min, wd.x_max, wd.z_min, wd.z_max):
                raise SceneError(f"window {wd.name}: the box x[{wd.x_min}, {wd.x_max}] z[{wd.z_min}, {wd.z_max}] lies "
                                 f"outside the tank {box}")
        if ins.transmission is not None:
            gauge = {g.name: g.x for g in ins.gauges}
            t = ins.transmission
            if not gauge[t.incident] < t.structure_x < gauge[t.transmitted]:
                raise SceneError(f"instruments.transmission: the structure (x = {t.structure_x}) must lie between the "
                                 f"incident gauge (x = {gauge[t.incident]}) and the transmitted one "
                                 f"(x = {gauge[t.transmitted]})")
        if ins.crest is not None:
            x_max = x1 if ins.crest.x_max < 0 else ins.crest.x_max
            if not x0 <= ins.crest.x_min < x_max <= x1:
                raise SceneError(f"instruments.crest: [{ins.crest.x_min}, {x_max}] is not a range inside the tank "
                                 f"[{x0}, {x1}]")

    @property
    def h(self) -> float:
        """Smoothing length [m]."""
        return self.h_factor * self.dx

    # -- construction from data -------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Scene":
        return _build(cls, data, "")

    @classmethod
    def from_toml(cls, path: str | Path) -> "Scene":
        path = Path(path)
        try:
            data = tomllib.loads(path.read_text())
        except FileNotFoundError:
            raise SceneError(f"scene file {path} does not exist") from None
        except tomllib.TOMLDecodeError as exc:
            raise SceneError(f"scene file {path}: malformed TOML ({exc})") from None
        return cls.from_dict(data)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def with_overrides(self, overrides: dict[str, Any]) -> "Scene":
        """A new scene with dotted keys replaced, e.g. {"dx": 0.01, "solver.ksp_rtol": 1e-6}."""
        data = self.to_dict()
        for key, value in overrides.items():
            parts = key.split(".")
            target = data
            for part in parts[:-1]:
                if not isinstance(target.get(part), dict):
                    raise SceneError(f"{key}: unknown key (no section {part!r})")
                target = target[part]
            if parts[-1] not in target:
                raise SceneError(f"{key}: unknown key")
            if isinstance(target[parts[-1]], dict) and isinstance(value, dict):
                target[parts[-1]].update(value)
            else:
                target[parts[-1]] = value
        return Scene.from_dict(data)


def _build(cls: type, data: Any, where: str) -> Any:
    """Construct dataclass `cls` from `data`, checking keys and types."""
    if not isinstance(data, dict):
        raise SceneError(f"{where or 'scene'}: must be a table, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    names = {f.name: f for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            raise SceneError(f"{where}{key}: unknown key; allowed: {', '.join(names)}")
    kwargs = {}
    for name, f in names.items():
        key = f"{where}{name}"
        if name not in data:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise SceneError(f"{key}: missing value")
            continue
        kwargs[name] = _coerce(hints[name], data[name], key)
    return cls(**kwargs)


def _coerce(hint: Any, value: Any, key: str) -> Any:
    origin = typing.get_origin(hint)
    if hint == str | Scheme:  # a scheme by name, or in full (a study's variant, or a scene written out)
        if isinstance(value, (str, Scheme)):
            return value
        return _build(Scheme, value, key + ".")
    if origin in (typing.Union, types.UnionType):  # X | None: a missing section is None, a given one is an X
        if value is None:
            return None
        hint = next(arg for arg in typing.get_args(hint) if arg is not type(None))
        origin = typing.get_origin(hint)
    if dataclasses.is_dataclass(hint):
        return _build(hint, value, key + ".")
    if origin is tuple:
        item = typing.get_args(hint)[0]
        if isinstance(value, dict):
            value = [value]
        if not isinstance(value, (list, tuple)):
            raise SceneError(f"{key}: must be a list of tables")
        return tuple(_coerce(item, v, f"{key}[{k}]") for k, v in enumerate(value))
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(f"{key}: must be a number, got {value!r}")
        return float(value)
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SceneError(f"{key}: must be an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise SceneError(f"{key}: must be true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise SceneError(f"{key}: must be a string, got {value!r}")
        return value
    return value
