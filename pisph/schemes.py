"""Named numerical schemes: each a frozen, documented set of numerical choices that a scene picks by name.

A scene says `scheme = "NAME"`; its `[solver]` table may then override only the tuning values that
scheme reads (`Scheme.tunables`). A choice is never a scene switch: a different set of choices is a
different scheme. How each scheme behaves, in numbers, is in docs/validation.md.

The choices (`Scheme` fields) and where they act:

- `ppe_source`: "density_invariant" is the paper's Eq. (10), S = alpha (rho0 - rho*)/(rho0 dt^2);
  "divergence_free" is S = div u* / dt (Cummins & Rudman 1999) followed by a second solve that moves
  the particles back to rho0 (the two-step projection of Hu & Adams 2007; `projection.correct_density`).
- `laplacian`: "standard" is Eq. (20); "corrected" adds the first-moment correction that makes it exact
  for a linear pressure on disordered particles (`ppe_assembly.py`).
- `gradient_floor`: floor on the eigenvalues of the renormalisation of the corrected pressure gradient
  (`operators.pressure_gradient_corrected`).
- `surface_detection`: "density" is the paper's rho* < ratio rho0 test; "density_or_umbrella" also flags
  particles with nothing over them (Marrone et al. 2010; `free_surface.open_umbrella`).
- `operator_positions`: where the PPE, the wall condition, the gradient and (for the divergence-free source) the
  surface test are evaluated: "predicted" r* (the paper), "start" r_n, "filtered" r_n + noise_damping (u* - <u*>) dt,
  <u*> the local linear fit of u* (`projection.Projection.filtered_positions`).
- `position_update`: "trapezoid" is Eq. (13); "projected" is r_{n+1} = r_n + u_{n+1} dt.
- `surface_condition`: "dirichlet" is the paper's P = 0 on the surface particles; "robin" puts P = 0 half a
  spacing beyond them along the outward normal, P_a + (dx/2) n . grad P_a = 0 in the matrix
  (`ppe_assembly._surface_row`; films and spray keep P = 0). P = 0 on the particles is P = 0 dx/2 inside the
  water, a first-order error the collapse of a column gains energy from and waves grow by; "robin" takes both
  away (tests/test_dam_break.py; docs/validation.md, "The surface condition").
- `shifting_coefficient`: None, or the coefficient A of Fickian shifting (Lind et al. 2012; `shifting.py`).
- `noise_filter`: None, or the share eps of the particle-scale velocity taken off the prediction each step,
  u* -= eps (u* - <u*>), <u*> the local linear fit of u* (`projection.filter_noise`).
- `skin_correction` (divergence-free schemes): the share of the density error that the density correction takes each
  step in the skin under a free surface, where its reference is the cut lattice's density
  (`projection.correct_density`).
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .errors import SceneError

PPE_SOURCES = ("density_invariant", "divergence_free")
LAPLACIANS = ("standard", "corrected")
SURFACE_DETECTIONS = ("density", "density_or_umbrella")
OPERATOR_POSITIONS = ("predicted", "start", "filtered")
POSITION_UPDATES = ("trapezoid", "projected")
SURFACE_CONDITIONS = ("dirichlet", "robin")

# Tuning values: name -> (what it is, check). A scheme reads a tuning value when its own value is not None.
TUNING_DOC = {
    "ksp_rtol": "relative tolerance of the GMRES solve of the PPE",
    "correction_rtol": "relative tolerance of the density-correction solve (divergence-free schemes)",
    "correction_max_it": "GMRES iterations of the density-correction solve at most; it ends there, converged or not",
    "ksp_max_it": "GMRES iteration limit",
    "amg_reuse": "PPE solves that share one BoomerAMG set-up (`pressure_solve.py`)",
    "free_surface_ratio": "summation density over rho0 (at the PPE's positions; r* for the density-invariant source) below which a particle is a surface particle",
    "density_relaxation": "share of the density error the density-invariant source removes per step (Eq. 10: 1)",
    "noise_damping": "how implicitly particle-scale noise is taken by the filtered positions",
    "shifting_coefficient": "A of the shifting distance D = A h |u| dt",
    "shifting_max_fraction": "largest shift, as a fraction of dx",
    "noise_filter": "share of the velocity's departure from its local linear fit taken off the prediction each step",
    "skin_correction": "share of the skin's density error (under a free surface) the density correction takes a step",
}


@dataclass(frozen=True)
class Scheme:
    """One tested combination of numerical choices and the default of each tuning value it reads."""

    name: str
    ppe_source: str
    laplacian: str
    gradient_floor: float
    surface_detection: str
    operator_positions: str
    position_update: str
    surface_condition: str
    # tuning values; None: the scheme does not read it
    ksp_rtol: float = 1.0e-8
    ksp_max_it: int = 500
    amg_reuse: int = 20
    free_surface_ratio: float = 0.95
    correction_rtol: float | None = None
    correction_max_it: int | None = None
    density_relaxation: float | None = None
    noise_damping: float | None = None
    shifting_coefficient: float | None = None
    shifting_max_fraction: float | None = None
    noise_filter: float | None = None
    skin_correction: float | None = None

    def __post_init__(self) -> None:
        where = f"scheme {self.name!r}"
        for key, value, choices in (("ppe_source", self.ppe_source, PPE_SOURCES),
                                    ("laplacian", self.laplacian, LAPLACIANS),
                                    ("surface_detection", self.surface_detection, SURFACE_DETECTIONS),
                                    ("operator_positions", self.operator_positions, OPERATOR_POSITIONS),
                                    ("position_update", self.position_update, POSITION_UPDATES),
                                    ("surface_condition", self.surface_condition, SURFACE_CONDITIONS)):
            if value not in choices:
                raise SceneError(f"{where}: {key} must be one of {choices}, got {value!r}")
        if (self.density_relaxation is None) != (self.ppe_source != "density_invariant"):
            raise SceneError(f"{where}: density_relaxation goes with ppe_source = 'density_invariant' (and only there)")
        for key in ("correction_rtol", "correction_max_it", "skin_correction"):  # the density correction's
            if (getattr(self, key) is None) != (self.ppe_source != "divergence_free"):
                raise SceneError(f"{where}: {key} goes with ppe_source = 'divergence_free' (and only there)")
        if (self.noise_damping is None) != (self.operator_positions != "filtered"):
            raise SceneError(f"{where}: noise_damping goes with operator_positions = 'filtered' (and only there)")
        if self.operator_positions != "predicted" and self.position_update != "projected":
            # shallow-water analysis of the step: |amplification| = sqrt(1 + (omega dt)^2 / 2) per step
            raise SceneError(f"{where}: operator_positions = {self.operator_positions!r} needs position_update = "
                             f"'projected' (with the trapezoid update every wave grows)")
        if (self.shifting_coefficient is None) != (self.shifting_max_fraction is None):
            raise SceneError(f"{where}: shifting_coefficient and shifting_max_fraction go together")
        _check_range(self.gradient_floor, 0.1, 1.0, f"{where}: gradient_floor")
        _check_tuning(self, "solver.")

    @property
    def shifting(self) -> bool:
        return self.shifting_coefficient is not None

    @property
    def tunables(self) -> tuple[str, ...]:
        """The tuning values this scheme reads (a scene may override these, and only these)."""
        return tuple(key for key in TUNING_DOC if getattr(self, key) is not None)

    def tuned(self, overrides: dict[str, object], where: str = "solver.") -> "Scheme":
        """This scheme with some tuning values replaced; a value the scheme does not read is refused."""
        for key in overrides:
            if key not in TUNING_DOC:
                raise SceneError(f"{where}{key}: unknown key; tuning values: {', '.join(TUNING_DOC)}")
            if getattr(self, key) is None:
                raise SceneError(f"{where}{key}: scheme {self.name!r} does not use it (it reads: "
                                 f"{', '.join(self.tunables)})")
        return dataclasses.replace(self, **overrides) if overrides else self


def _check_range(value, low: float, high: float, key: str, *, open_low: bool = False) -> None:
    ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (low < value if open_low else low <= value) and value <= high
    if not ok:
        raise SceneError(f"{key}: must be in {'(' if open_low else '['}{low}, {high}], got {value!r}")


def _check_tuning(scheme: Scheme, where: str) -> None:
    _check_range(scheme.ksp_rtol, 0.0, 1.0e-2, f"{where}ksp_rtol", open_low=True)
    for key in ("ksp_max_it", "correction_max_it"):
        value = getattr(scheme, key)
        if value is not None and not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
            raise SceneError(f"{where}{key}: must be a positive integer, got {value!r}")
    if not (isinstance(scheme.amg_reuse, int) and not isinstance(scheme.amg_reuse, bool)
            and 1 <= scheme.amg_reuse <= 1000):
        raise SceneError(f"{where}amg_reuse: must be an integer in [1, 1000], got {scheme.amg_reuse!r}")
    _check_range(scheme.free_surface_ratio, 0.5, 1.0, f"{where}free_surface_ratio", open_low=True)
    if scheme.correction_rtol is not None:
        _check_range(scheme.correction_rtol, 0.0, 1.0e-1, f"{where}correction_rtol", open_low=True)
    if scheme.density_relaxation is not None:
        _check_range(scheme.density_relaxation, 0.0, 1.0, f"{where}density_relaxation", open_low=True)
    if scheme.noise_damping is not None:
        _check_range(scheme.noise_damping, 0.0, 8.0, f"{where}noise_damping")  # tried up to 4; 8: headroom
    if scheme.shifting_coefficient is not None:
        _check_range(scheme.shifting_coefficient, 0.0, 10.0, f"{where}shifting_coefficient", open_low=True)
        _check_range(scheme.shifting_max_fraction, 0.0, 1.0, f"{where}shifting_max_fraction", open_low=True)
    if scheme.noise_filter is not None:
        _check_range(scheme.noise_filter, 0.0, 0.5, f"{where}noise_filter")
    if scheme.skin_correction is not None:
        _check_range(scheme.skin_correction, 0.0, 1.0, f"{where}skin_correction", open_low=True)


# The density correction removes the density error of the step, and what a partial solve leaves of it the next
# step's correction takes with the rest, so it need not be solved to the pressure's accuracy: it ends after
# CORRECTION_MAX_IT GMRES iterations (tests/test_pressure_solve.py::test_a_loose_density_correction_keeps_the_density).
# A fixed count, not a loose tolerance: round-off changes the count a loose tolerance stops at, and two runs that
# should agree drift apart behind a wave (tests/test_flume.py::test_two_equivalent_runs_agree_behind_the_wave);
# the rare correction that converges sooner stops at 1e-5, where that no longer shows
# (docs/validation.md#the-pressure-solve).
CORRECTION_RTOL = 1.0e-5
CORRECTION_MAX_IT = 2

GUI2015 = Scheme(
    name="gui2015",
    # The paper's method (METHOD section 2): density-invariant source (Eq. 10), Laplacian of Eq. (20), the
    # density free-surface test, operators at r*, the trapezoid update (Eq. 13), no shifting. Two departures,
    # without which still water does not stand: the Adami et al. (2012) wall condition (`wall_pressure.py`)
    # and the renormalised pressure gradient (the symmetric Eq. 17 lets the top layer fall:
    # tests/test_operators.py). For reproducing the paper; its limits are in docs/validation.md.
    ppe_source="density_invariant", laplacian="standard", gradient_floor=0.4, surface_detection="density",
    operator_positions="predicted", position_update="trapezoid", surface_condition="dirichlet",
    density_relaxation=1.0,
)

PISPH = Scheme(
    name="pisph",
    # pisph's default: the two-step divergence-free projection with the corrected Laplacian (disordered water
    # stays calm: tests/test_disorder.py), the umbrella surface test (large crests: tests/test_free_surface.py),
    # operators at the filtered positions with the projected update (waves are not damped by the step:
    # tests/test_wave_damping.py), P = 0 where the water ends (the collapse gains no energy:
    # tests/test_dam_break.py), and shifting.
    ppe_source="divergence_free", laplacian="corrected", gradient_floor=0.4, surface_detection="density_or_umbrella",
    operator_positions="filtered", position_update="projected", surface_condition="robin", noise_damping=2.0,
    shifting_coefficient=2.0, shifting_max_fraction=0.2, correction_rtol=CORRECTION_RTOL,
    correction_max_it=CORRECTION_MAX_IT,
    # The noise filter takes the kick a step that the compact Laplacian's answer to particle-scale divergence gives,
    # which the dam break otherwise piles up past its initial energy at small steps; with half the skin's density
    # error corrected a step, the collapse never rises above its initial energy (tests/test_dam_break.py).
    noise_filter=0.1, skin_correction=0.5,
    # The PPE to 1e-5: the density correction takes what the solve leaves of the density error, so a tighter
    # tolerance buys nothing measurable on the flume, the breakwater or the porous bed (bench/flume_reflection.py,
    # tests/test_flume.py::test_two_equivalent_runs_agree_behind_the_wave; docs/validation.md#the-pressure-solve).
    ksp_rtol=1.0e-5,
)

IMPACT = Scheme(
    name="impact",
    # For violent flows (impact, run-up): the two-step divergence-free projection, a gradient that never
    # amplifies a truncated support (floor 1.0), no shifting (tests/test_dam_break.py).
    ppe_source="divergence_free", laplacian="standard", gradient_floor=1.0, surface_detection="density",
    operator_positions="predicted", position_update="trapezoid", surface_condition="dirichlet",
    correction_rtol=CORRECTION_RTOL, correction_max_it=CORRECTION_MAX_IT, skin_correction=1.0,
)

SCHEMES: dict[str, Scheme] = {s.name: s for s in (PISPH, GUI2015, IMPACT)}


def scheme_variant(base: str, **changes) -> dict:
    """Scene overrides putting a scene on a variant of a named scheme, named after its changes, as a study of
    the choices or a test does (cases and users pick names)."""
    label = ",".join(f"{key}={value}" for key, value in changes.items())
    return {"scheme": dataclasses.replace(get_scheme(base), name=f"{base}[{label}]", **changes)}
DEFAULT_SCHEME = PISPH.name


def get_scheme(name: str, where: str = "scheme") -> Scheme:
    """The registered scheme `name`."""
    if name not in SCHEMES:
        raise SceneError(f"{where}: unknown scheme {name!r}; known schemes: {', '.join(SCHEMES)}")
    return SCHEMES[name]
