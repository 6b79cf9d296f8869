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

from .errors import SceneError
from .kernels import KERNEL_IDS
from .wave_maker import THEORIES

# h/dx: below 1.0 the kernel sees too few neighbours; at 2.0 the dam-break surge tip went
# through the floor (measured at 20 and 40 particles across), at 1.8 it held.
H_FACTOR_RANGE = (1.0, 1.8)
# Courant number: below 0.1 the per-step error of the approximate projection adds up; the
# dam break gained kinetic energy (1.07 x its initial potential energy at 0.05, 0.79 at 0.075,
# 0.66 from 0.1 to 0.5, 20 particles across, t = 0.4 s).
COURANT_RANGE = (0.1, 0.5)
PPE_SOURCES = ("density_invariant", "divergence_free")
PRESSURE_GRADIENTS = ("corrected", "symmetric")
LAPLACIANS = ("standard", "corrected")
FREE_SURFACE_DETECTIONS = ("density", "density_or_umbrella")
POSITION_UPDATES = ("trapezoid", "projected")
PPE_POSITIONS = ("predicted", "start", "filtered")
WAVE_MAKERS = ("solitary",)
DAMPING_PROFILES = ("smooth", "paper")
GAUGE_METHODS = ("column", "nearest_surface")


def _one_of(value, choices, key: str) -> None:
    if value not in choices:
        raise SceneError(f"{key}: must be one of {choices}, got {value!r}")


def _positive(value: float, key: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise SceneError(f"{key}: must be a positive number, got {value!r}")


def _in_range(value: float, low: float, high: float, key: str, *, open_low: bool = False) -> None:
    ok = (low < value if open_low else low <= value) and value <= high
    if not (math.isfinite(value) and ok):
        bracket = "(" if open_low else "["
        raise SceneError(f"{key}: must be in {bracket}{low}, {high}], got {value!r}")


@dataclass(frozen=True)
class Tank:
    """Rectangular tank [0, length] x [0, height]: a floor, walls left and right, open top.

    periodic: no side walls; what leaves at x = length comes back at x = 0 (a channel).
    lid: a wall on top as well (a closed channel or box).
    """

    length: float
    height: float
    periodic: bool = False
    lid: bool = False

    def __post_init__(self) -> None:
        _positive(self.length, "tank.length")
        _positive(self.height, "tank.height")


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
    """Pressure Poisson equation and free-surface options (METHOD sections 2 and 4; `projection.py`)."""

    ppe_source: str = "density_invariant"  # the paper's Eq. (10); or "divergence_free"
    # Fraction of the density error the density-invariant source asks to remove in one step: 1 is the
    # paper's Eq. (10); < 1 under-relaxes it (`Projection.advance`, measured stability window there).
    density_relaxation: float = 1.0
    # Positions at which the PPE operators, the wall pressure and the pressure gradient are evaluated
    # (`Projection._operator_positions`): "predicted" r* (the paper), "start" r_n, or "filtered"
    # r_n + noise_damping (u* - <u*>) dt, <u*> the kernel average of the predicted velocity.
    ppe_positions: str = "predicted"
    noise_damping: float = 2.0  # with ppe_positions = "filtered"
    density_correction: bool = True  # with divergence_free: second solve moving particles back to rho0
    pressure_gradient: str = "corrected"  # renormalised difference form; "symmetric" is the paper's Eq. (17)
    # PPE Laplacian (`ppe_assembly.py`): "standard" is the paper's Eq. (20); "corrected" adds the first-moment
    # correction that makes it exact for a linear pressure on disordered particles (the hydrostatic field).
    laplacian: str = "standard"
    # Floor on the eigenvalues of the renormalisation matrix of the corrected gradient. 0.4 keeps the top
    # layer of a lattice exact (its eigenvalues are 0.50 and 0.77), so still water stays hydrostatic; 1.0
    # never amplifies a truncated support, which keeps violent flows (surge, impact) from gaining energy.
    gradient_eigenvalue_floor: float = 0.4
    free_surface_ratio: float = 0.95  # rho*/rho0 below this marks a surface particle
    # "density" is the paper's test (rho* < free_surface_ratio rho0); "density_or_umbrella" also flags a particle
    # with no neighbour over it (`free_surface.open_umbrella`: the density test misses the top of a large crest).
    free_surface_detection: str = "density"
    ksp_rtol: float = 1.0e-8
    ksp_max_it: int = 500
    # Solves that share one BoomerAMG set-up (1: a new set-up every solve). A set-up is also made when the
    # iterations grow past twice (or 3 more than) those after the last one, when a solve fails, when the
    # number of unknowns changes, and after every spatial re-sort (every 20 steps, and after any migration):
    # with one solve a step any value >= 20 is the same. 20 against 10 (`bench/amg_reuse.py`, 1 rank,
    # 2026-12-13, two runs): still water 164 K (1 solve a step) set-up 20.3 -> 12.8 ms per step, Krylov
    # 98 -> 101, 5.40 -> 5.53 iterations, the whole step within noise (-1.5 % / +4.7 %); solitary_flat
    # (2 solves) set-up 4.75 -> 2.40, 5.00 iterations both, step -2 % / -9 %; dam_break (2 solves, its
    # growing iterations trigger set-ups) 9.8 -> 10.6 iterations, step -11 % / -4 %. The solution is the
    # same to ksp_rtol either way.
    amg_reuse: int = 20
    # Weight of the impact term rho (v_n / dt) d of the wall pressure (`wall_pressure.py`), in [0, 1] for every
    # fluid particle; negative: automatic (`Projection._impact_weights`: 1 for every fluid particle with the
    # divergence-free source, only for free-surface particles with the density-invariant one).
    wall_impact: float = -1.0
    # Position update: "trapezoid" is the paper's Eq. (13), r += (u_n + u_{n+1}) dt / 2; "projected" is
    # r += u_{n+1} dt, the positions at which the density-invariant PPE made rho = rho0.
    position_update: str = "trapezoid"

    def __post_init__(self) -> None:
        _one_of(self.ppe_source, PPE_SOURCES, "solver.ppe_source")
        _one_of(self.position_update, POSITION_UPDATES, "solver.position_update")
        _one_of(self.ppe_positions, PPE_POSITIONS, "solver.ppe_positions")
        _in_range(self.noise_damping, 0.0, 8.0, "solver.noise_damping")  # measured up to 4; 8: untested headroom
        _in_range(self.density_relaxation, 0.0, 1.0, "solver.density_relaxation", open_low=True)
        if self.density_relaxation != 1.0 and self.ppe_source != "density_invariant":
            raise SceneError("solver.density_relaxation: applies to ppe_source = 'density_invariant' only")
        if self.ppe_positions != "predicted" and self.position_update != "projected":
            # shallow-water analysis of the step: |amplification| = sqrt(1 + (omega dt)^2 / 2) per step
            raise SceneError(f"solver.ppe_positions = {self.ppe_positions!r} needs solver.position_update = "
                             f"'projected' (with the trapezoid update every wave grows)")
        _one_of(self.pressure_gradient, PRESSURE_GRADIENTS, "solver.pressure_gradient")
        _one_of(self.laplacian, LAPLACIANS, "solver.laplacian")
        if self.laplacian == "corrected" and self.pressure_gradient != "corrected":
            raise SceneError("solver.laplacian = 'corrected' needs solver.pressure_gradient = 'corrected' (its "
                             "correction is that gradient's renormalisation)")
        _in_range(self.gradient_eigenvalue_floor, 0.1, 1.0, "solver.gradient_eigenvalue_floor")
        _in_range(self.free_surface_ratio, 0.5, 1.0, "solver.free_surface_ratio", open_low=True)
        _one_of(self.free_surface_detection, FREE_SURFACE_DETECTIONS, "solver.free_surface_detection")
        _in_range(self.ksp_rtol, 0.0, 1.0e-2, "solver.ksp_rtol", open_low=True)
        if not (math.isfinite(self.wall_impact) and self.wall_impact <= 1.0):
            raise SceneError(f"solver.wall_impact: must be in [0, 1] (or negative for automatic), got {self.wall_impact!r}")
        if not (isinstance(self.ksp_max_it, int) and self.ksp_max_it >= 1):
            raise SceneError(f"solver.ksp_max_it: must be a positive integer, got {self.ksp_max_it!r}")
        if not (isinstance(self.amg_reuse, int) and 1 <= self.amg_reuse <= 1000):
            raise SceneError(f"solver.amg_reuse: must be an integer in [1, 1000], got {self.amg_reuse!r}")


@dataclass(frozen=True)
class Shifting:
    """Fickian particle shifting (Lind et al. 2012; D = A h |u| dt, Skillen et al. 2013)."""

    enabled: bool = False
    coefficient: float = 2.0  # A
    max_fraction: float = 0.2  # |shift| capped at this fraction of dx
    reference_speed: float = 0.0  # U_ref [m/s]: D uses max(|u|, U_ref), so slow fluid is shifted too

    def __post_init__(self) -> None:
        _in_range(self.coefficient, 0.0, 10.0, "shifting.coefficient", open_low=True)
        _in_range(self.max_fraction, 0.0, 1.0, "shifting.max_fraction", open_low=True)
        if not (math.isfinite(self.reference_speed) and self.reference_speed >= 0):
            raise SceneError(f"shifting.reference_speed: must be >= 0, got {self.reference_speed!r}")


@dataclass(frozen=True)
class Output:
    interval: float = 0.05  # simulated seconds between particle snapshots; 0 = start and end only
    directory: str = ""  # empty: out/<scene name>

    def __post_init__(self) -> None:
        if not (math.isfinite(self.interval) and self.interval >= 0):
            raise SceneError(f"output.interval: must be >= 0, got {self.interval!r}")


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
class Instruments:
    """What is measured, every `interval` seconds of simulated time (0: every step)."""

    interval: float = 0.0
    gauges: tuple[Gauge, ...] = ()
    probes: tuple[Probe, ...] = ()
    profiles: tuple[Profile, ...] = ()
    crest: Crest | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.interval) and self.interval >= 0):
            raise SceneError(f"instruments.interval: must be >= 0, got {self.interval!r}")
        names = [i.name for i in (*self.gauges, *self.probes, *self.profiles)]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:
            raise SceneError(f"instruments: names must be unique, repeated: {', '.join(repeated)}")

    @property
    def empty(self) -> bool:
        return not (self.gauges or self.probes or self.profiles or self.crest)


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
    fluid: tuple[FluidBlock, ...]
    h_factor: float = 1.3  # h / dx
    kernel: str = "cubic_spline"
    courant: float = 0.2  # dt <= courant * h / max|u|
    dt_max: float = 0.01
    physics: Physics = field(default_factory=Physics)
    solver: Solver = field(default_factory=Solver)
    shifting: Shifting = field(default_factory=Shifting)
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
        if not self.fluid:
            raise SceneError("fluid: a scene needs at least one fluid block")
        for k, block in enumerate(self.fluid):
            if block.x_min < 0 or block.x_max > self.tank.length or block.z_min < 0 or block.z_max > self.tank.height:
                raise SceneError(
                    f"fluid[{k}]: block x[{block.x_min}, {block.x_max}] z[{block.z_min}, {block.z_max}] "
                    f"lies outside the tank [0, {self.tank.length}] x [0, {self.tank.height}]")
            for name, size in (("x", block.x_max - block.x_min), ("z", block.z_max - block.z_min)):
                if size < self.dx * (1 - 1e-9):
                    raise SceneError(f"fluid[{k}]: extent in {name} ({size}) is smaller than dx ({self.dx})")
        if self.dx > min(self.tank.length, self.tank.height) / 4:
            raise SceneError(f"dx: {self.dx} is too coarse for a tank of {self.tank.length} x {self.tank.height}")
        self._check_flume()
        self._check_instruments()

    @property
    def still_water_depth(self) -> float:
        """Top of the fluid block at the left end of the tank (the still-water level at the wave maker) [m]."""
        at_left = [b for b in self.fluid if b.x_min <= 0.5 * self.dx]
        return max((b.z_max for b in at_left), default=max(b.z_max for b in self.fluid))

    def damping_start(self) -> float:
        """x where the damping zone begins (the tank length without one) [m]."""
        return self.tank.length - self.damping.length if self.damping else self.tank.length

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
        if not any(b.x_min <= 0.5 * self.dx and b.z_min <= 0.5 * self.dx for b in self.fluid):
            raise SceneError("wave_maker: needs a fluid block against the piston (x_min = 0, z_min = 0)")
        ratio = self.wave_maker.amplitude / depth
        if ratio > MAX_AMPLITUDE_RATIO:
            raise SceneError(f"wave_maker.amplitude: A/d = {ratio:.3g} (A = {self.wave_maker.amplitude}, still depth "
                             f"{depth}) is above {MAX_AMPLITUDE_RATIO}, beyond the piston's solitary-wave theories")
        stroke = self.paddle().stroke
        room = self.damping_start()
        if stroke >= room:
            raise SceneError(f"wave_maker.amplitude: the piston stroke = {stroke:.4g} m is longer than the "
                             f"{room:.4g} m of tank in front of the piston (before any damping zone)")
        if depth + 2.0 * self.wave_maker.amplitude > tank.height:
            raise SceneError(f"tank.height: {tank.height} m leaves no room above the crest (d + 2A = "
                             f"{depth + 2.0 * self.wave_maker.amplitude:.4g} m)")

    def _check_instruments(self) -> None:
        tank, ins = self.tank, self.instruments
        for g in ins.gauges:
            if not 0.0 <= g.x <= tank.length:
                raise SceneError(f"gauge {g.name}: x = {g.x} lies outside the tank [0, {tank.length}]")
        for pr in ins.probes:
            if not (0.0 <= pr.x <= tank.length and 0.0 <= pr.z <= tank.height):
                raise SceneError(f"probe {pr.name}: ({pr.x}, {pr.z}) lies outside the tank "
                                 f"[0, {tank.length}] x [0, {tank.height}]")
        for pf in ins.profiles:
            z_max = tank.height if pf.z_max < 0 else pf.z_max
            if not (0.0 <= pf.x <= tank.length and 0.0 <= pf.z_min < z_max <= tank.height):
                raise SceneError(f"profile {pf.name}: the line x = {pf.x}, z in [{pf.z_min}, {z_max}] is not inside "
                                 f"the tank [0, {tank.length}] x [0, {tank.height}]")
        if ins.crest is not None:
            x_max = tank.length if ins.crest.x_max < 0 else ins.crest.x_max
            if not 0.0 <= ins.crest.x_min < x_max <= tank.length:
                raise SceneError(f"instruments.crest: [{ins.crest.x_min}, {x_max}] is not a range inside the tank "
                                 f"[0, {tank.length}]")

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
