"""Instruments of a scene: wave gauges, pressure probes, velocity profiles and a crest tracker.

All of them read the owned particles of every rank (sums reduced over the ranks,
candidates gathered), so a gauge on a slab boundary reads what it reads on one
rank. Elevations are above the still-water level d of the scene.

Wave gauge methods:
- "column" (the default): eta = D(x) - D_still(x) with D the kernel-integrated water column
  (`interpolation.column_depth`) and D_still that of the still water (the water level's lattice; the
  level less the floor without one). It counts every fluid particle under the gauge (in a porous
  bed too), so it does not jump when the surface flag of a particle flickers, and it is smooth over 4 dx.
- "nearest_surface" (the paper's): the mean height of the three surface particles
  nearest to the gauge line, plus dx/2 (a particle's centre lies half a spacing below
  the surface of its cell). It follows the particle noise of the surface, and reads NaN
  before the first step (surface particles are flagged by the step's PPE).
Both need a single-valued surface (no overturning); a splash over the gauge counts as water.

Pressure probe: Shepard interpolation over fluid and solid particles (the solids carry
the extrapolated wall pressure, so a probe next to a wall keeps a full support),
p = sum V_b p_b W / sum V_b W; dynamic pressure p - rho0 g (level - z). Velocity profiles
interpolate over the fluid only. A point whose fluid weight sum_fluid V_b W is below
WET_FRACTION of a full support reads NaN (dry, or out of the fluid's reach).

Crest tracker: eta on a line of points dx apart along [x_min, x_max] with the column
method; records max eta and its x at every sample, and the envelope max_t eta(x).

Case clock (`[instruments.clock]`): the column elevation at x = crest_at is sampled with the series; the
crest's passage is the time of the first crest there (a parabola through the three samples around it), and
profile times are then on the case clock. Such profiles are sampled with every series sample and read at
the requested times by linear interpolation between the two samples around them, once the crest has
passed (before that, `records()` lists none).

Windows: the particles inside a box, gathered from every rank and ordered by gid, every window interval.
"""
from __future__ import annotations

import numpy as np

from .geometry import still_water
from .interpolation import COLUMN_H_FACTOR, column_depth, point_sums
from .kernels import kernel_id
from .particles import FLUID, Particles
from .scene import Scene
from .wave_coefficients import first_crest

WET_FRACTION = 0.2  # a full support sums to 1; at a flat free surface about 0.5, at a fluid corner 0.25
NEAREST_COUNT = 3  # surface particles averaged by the paper's gauge
WINDOW_FIELDS = ("gid", "x", "z", "u", "w", "p", "kind", "zone")


def _parabola_peak(t: np.ndarray, y: np.ndarray) -> float:
    """The time of the vertex of the parabola through three samples (the middle one the largest)."""
    (t0, t1, t2), (y0, y1, y2) = t, y
    d1, d2 = (y1 - y0) / (t1 - t0), (y2 - y1) / (t2 - t1)
    curvature = (d2 - d1) / (t2 - t0)
    if curvature >= 0:
        return float(t1)
    return float(0.5 * (t0 + t1) - d1 / (2 * curvature))


def water_depth(xs: np.ndarray, p: Particles, n: int, dx: float, decomposition) -> np.ndarray:
    """Water depth above z = 0 at the points xs (any order) from the owned particles p[:n] of every rank
    (collective): the column integral of `interpolation.column_depth`."""
    order = np.argsort(xs, kind="stable")
    local = column_depth(xs[order], p.x, p.kind, n, dx * dx, COLUMN_H_FACTOR * dx)
    total = decomposition.sum(local)
    depth = np.empty_like(total)
    depth[order] = total
    return depth


class InstrumentSet:
    """Samples the scene's instruments; `records()` gives what they read so far (on every rank)."""

    def __init__(self, scene: Scene, decomposition) -> None:
        self.scene = scene
        self.decomposition = decomposition
        self.spec = scene.instruments
        self.level = scene.still_level  # eta counts from it
        self.kernel = kernel_id(scene.kernel)
        tank = scene.tank
        self.times: list[float] = []
        self.gauge_series: dict[str, list[float]] = {g.name: [] for g in self.spec.gauges}
        self.probe_series: dict[str, list[tuple[float, float]]] = {p.name: [] for p in self.spec.probes}
        self.profile_records: dict[str, list[dict[str, np.ndarray | float]]] = {p.name: [] for p in self.spec.profiles}
        self._profile_points = {}
        for pf in self.spec.profiles:
            z_max = tank.height if pf.z_max < 0 else pf.z_max
            self._profile_points[pf.name] = np.linspace(pf.z_min, z_max, pf.points)
        self._next_profile = {pf.name: 0 for pf in self.spec.profiles}
        self.crest_series: list[tuple[float, float]] = []  # (max eta, x of it)
        self.crest_x = np.zeros(0)
        self.envelope = np.zeros(0)
        if self.spec.crest is not None:
            x_max = tank.x_max if self.spec.crest.x_max < 0 else self.spec.crest.x_max
            count = int(np.floor((x_max - self.spec.crest.x_min) / scene.dx + 1e-9)) + 1
            self.crest_x = self.spec.crest.x_min + scene.dx * np.arange(count)
            self.envelope = np.full(count, -np.inf)
        self._next_time = 0.0
        self.clock = self.spec.clock
        self.clock_series: list[float] = []  # eta at clock.crest_at, with the series
        self.profile_series: dict[str, list[tuple[float, np.ndarray, np.ndarray, np.ndarray]]] = {
            pf.name: [] for pf in self.spec.profiles}  # with a clock: (time, u, w, fluid weight) at every sample
        self.window_frames: dict[str, list[dict[str, np.ndarray | float]]] = {wd.name: [] for wd in self.spec.windows}
        self._next_window = {wd.name: wd.t_min for wd in self.spec.windows}
        column = [g.x for g in self.spec.gauges if g.method == "column"]
        self._still_column = self._still_columns(np.array(column + list(self.crest_x) + self._clock_x()))

    def _clock_x(self) -> list[float]:
        return [] if self.clock is None else [self.clock.crest_at]

    def _still_columns(self, xs: np.ndarray) -> np.ndarray:
        """The still-water column the column method measures eta from, at xs: with a water level, the kernel
        integral of the still water's own lattice (over a floor step or a porous bed it is smoothed just as
        the moving water's is); without one, the level less the floor height."""
        scene = self.scene
        if scene.water_level is None or xs.size == 0:
            return self.level - scene.tank.floor_at(xs)
        x, _ = still_water(scene)
        order = np.argsort(xs, kind="stable")
        still = np.empty(xs.size)
        still[order] = column_depth(xs[order], x, np.zeros(x.size, np.int8), x.size, scene.dx ** 2,
                                    COLUMN_H_FACTOR * scene.dx)
        return still

    STATE = ("times", "gauge_series", "probe_series", "profile_records", "_next_profile", "crest_series", "envelope",
             "_next_time", "clock_series", "profile_series", "window_frames", "_next_window")

    def state(self) -> dict:
        """The readings so far and what is due next (`checkpoint.py`)."""
        return {key: getattr(self, key) for key in self.STATE}

    def restore(self, state: dict) -> None:
        for key in self.STATE:
            setattr(self, key, state[key])

    @property
    def active(self) -> bool:
        return not self.spec.empty

    # -- sampling --------------------------------------------------------------------------
    def sample(self, time: float, p: Particles, n: int, force: bool = False) -> bool:
        """Measure if a sample is due at `time` (collective: every rank calls it at the same time)."""
        if not self.active:
            return False
        due = force or time >= self._next_time - 1e-12
        profiles_due = [] if self.clock is not None else [
            pf for pf in self.spec.profiles
            if self._next_profile[pf.name] < len(pf.times) and time >= pf.times[self._next_profile[pf.name]] - 1e-12]
        windows_due = [wd for wd in self.spec.windows if time >= self._next_window[wd.name] - 1e-12
                       and (wd.t_max is None or time <= wd.t_max + 1e-12)]
        if not (due or profiles_due or windows_due):
            return False
        if due:
            self._sample_series(time, p, n)
            interval = self.spec.interval
            self._next_time = (np.floor(time / interval + 1e-9) + 1) * interval if interval > 0 else time
            if self.clock is not None and self.spec.profiles:
                self._sample_profile_series(time, p, n)
        for pf in profiles_due:
            self._sample_profile(pf, time, p, n)
        for wd in windows_due:
            self._sample_window(wd, time, p, n)
        return True

    def _sample_series(self, time: float, p: Particles, n: int) -> None:
        self.times.append(time)
        column = [g for g in self.spec.gauges if g.method == "column"]
        xs = np.array([g.x for g in column] + list(self.crest_x) + self._clock_x())
        depth = self._column(xs, p, n) - self._still_column
        if self.clock is not None:
            self.clock_series.append(float(depth[-1]))
            depth = depth[:-1]
        for g, eta in zip(column, depth[:len(column)]):
            self.gauge_series[g.name].append(float(eta))
        for g in self.spec.gauges:
            if g.method == "nearest_surface":
                self.gauge_series[g.name].append(self._nearest_surface(g.x, p, n))
        if self.crest_x.size:
            eta = depth[len(column):]
            k = int(np.argmax(eta))
            self.crest_series.append((float(eta[k]), float(self.crest_x[k])))
            np.maximum(self.envelope, eta, out=self.envelope)
        if self.spec.probes:
            px = np.array([pr.x for pr in self.spec.probes])
            pz = np.array([pr.z for pr in self.spec.probes])
            (pressure,), _ = self._interpolate(px, pz, p, n, [p.p], over_fluid=False)
            g, rho0 = self.scene.physics.gravity, self.scene.physics.rho0
            for pr, value in zip(self.spec.probes, pressure):
                self.probe_series[pr.name].append((float(value), float(value - rho0 * g * (self.level - pr.z))))

    def _profile_values(self, pf, p: Particles, n: int):
        z = self._profile_points[pf.name]
        return self._interpolate(np.full(z.size, pf.x), z, p, n, [p.u, p.w], over_fluid=True)

    def _sample_profile_series(self, time: float, p: Particles, n: int) -> None:
        """Every profile at once (one pass over the particles): (time, u, w, fluid weight) each."""
        specs = self.spec.profiles
        z = np.concatenate([self._profile_points[pf.name] for pf in specs])
        x = np.concatenate([np.full(self._profile_points[pf.name].size, pf.x) for pf in specs])
        (u, w), weight = self._interpolate(x, z, p, n, [p.u, p.w], over_fluid=True)
        start = 0
        for pf in specs:
            end = start + self._profile_points[pf.name].size
            self.profile_series[pf.name].append((time, u[start:end], w[start:end], weight[start:end]))
            start = end

    def _sample_window(self, wd, time: float, p: Particles, n: int) -> None:
        x, z = p.x[:n], p.z[:n]
        inside = np.flatnonzero((x >= wd.x_min) & (x <= wd.x_max) & (z >= wd.z_min) & (z <= wd.z_max))
        mine = {key: np.asarray(getattr(p, key)[inside]) for key in WINDOW_FIELDS}
        pieces = self.decomposition.allgather(mine)
        order = np.argsort(np.concatenate([piece["gid"] for piece in pieces]), kind="stable")  # as on one rank
        frame = {key: np.concatenate([piece[key] for piece in pieces])[order] for key in WINDOW_FIELDS}
        frame["time"] = time
        self.window_frames[wd.name].append(frame)
        self._next_window[wd.name] = wd.t_min + wd.interval * (np.floor((time - wd.t_min) / wd.interval + 1e-9) + 1)

    def crest_passage(self) -> float | None:
        """The time the crest passed clock.crest_at: the first rise of eta there above half its largest value
        that has fallen back below half (`wave_coefficients.first_crest`), at least half the wave maker's
        amplitude high (still-water noise is no crest); a parabola through the samples around its top.
        None before it has passed."""
        eta = np.asarray(self.clock_series)
        if self.clock is None or eta.size < 3:
            return None
        k = first_crest(eta)
        maker = self.scene.wave_maker
        if k is None or k == 0 or (maker is not None and eta[k] < 0.5 * maker.amplitude):
            return None
        t = np.asarray(self.times)
        return _parabola_peak(t[k - 1:k + 2], eta[k - 1:k + 2])

    def _clock_profiles(self) -> dict[str, list[dict[str, np.ndarray | float]]]:
        """Profiles at their case-clock times, from the continuous record (empty until the crest passed)."""
        event = self.crest_passage()
        out = {pf.name: [] for pf in self.spec.profiles}
        if event is None:
            return out
        for pf in self.spec.profiles:
            series = self.profile_series[pf.name]
            times = np.array([s[0] for s in series])
            for requested in pf.times:
                at = event + requested - self.clock.time
                k = int(np.searchsorted(times, at))
                if k == 0 or k >= times.size:
                    continue  # outside the record
                (t0, u0, w0, f0), (t1, u1, w1, f1) = series[k - 1], series[k]
                s = (at - t0) / (t1 - t0)
                out[pf.name].append({"requested_time": requested, "time": at, "z": self._profile_points[pf.name].copy(),
                                     "u": (1 - s) * u0 + s * u1, "w": (1 - s) * w0 + s * w1,
                                     "fluid_weight": (1 - s) * f0 + s * f1})
        return out

    def _sample_profile(self, pf, time: float, p: Particles, n: int) -> None:
        z = self._profile_points[pf.name]
        (u, w), weight = self._profile_values(pf, p, n)
        requested = pf.times[self._next_profile[pf.name]]
        self.profile_records[pf.name].append({"requested_time": requested, "time": time, "z": z.copy(),
                                              "u": u, "w": w, "fluid_weight": weight})
        self._next_profile[pf.name] += 1
        while self._next_profile[pf.name] < len(pf.times) and time >= pf.times[self._next_profile[pf.name]] - 1e-12:
            self._next_profile[pf.name] += 1  # two requested times inside one step: the first one is recorded

    # -- the measurements -----------------------------------------------------------------------
    def _column(self, xs: np.ndarray, p: Particles, n: int) -> np.ndarray:
        return water_depth(xs, p, n, self.scene.dx, self.decomposition)

    def _nearest_surface(self, x: float, p: Particles, n: int) -> float:
        """Mean z of the NEAREST_COUNT surface particles nearest the line x (all ranks), + dx/2, less the still level."""
        candidates = np.flatnonzero((p.kind[:n] == FLUID) & p.free_surface[:n])
        distance = np.abs(p.x[candidates] - x)
        keep = candidates[np.lexsort((p.gid[candidates], distance))[:NEAREST_COUNT]]
        mine = (np.abs(p.x[keep] - x), p.gid[keep], p.z[keep])
        pieces = self.decomposition.allgather(mine)
        distance = np.concatenate([piece[0] for piece in pieces])
        gid = np.concatenate([piece[1] for piece in pieces])
        z = np.concatenate([piece[2] for piece in pieces])
        if z.size == 0:
            return float("nan")
        best = np.lexsort((gid, distance))[:NEAREST_COUNT]
        return float(z[best].mean() + 0.5 * self.scene.dx - self.level)

    def _interpolate(self, px, pz, p: Particles, n: int, fields, over_fluid: bool):
        """Shepard-interpolated `fields` at points (NaN where dry) and the fluid weight there."""
        order = np.argsort(px, kind="stable")
        volume = p.mass / self.scene.physics.rho0
        values = np.vstack([np.asarray(f, np.float64) for f in fields])
        if not over_fluid:  # solids with no fluid in reach have P = 0 by default, not a pressure: leave them out
            volume = np.where((p.kind == FLUID) | (p.p != 0.0), volume, 0.0)
        wf, wa, sf, sa = point_sums(px[order], pz[order], p.x, p.z, volume, p.kind, values, n, self.scene.h,
                                    self.kernel)
        wf, wa, sf, sa = (self.decomposition.sum(a) for a in (wf, wa, sf, sa))
        weight, sums = (wf, sf) if over_fluid else (wa, sa)
        with np.errstate(invalid="ignore", divide="ignore"):
            result = np.where(wf >= WET_FRACTION, sums / weight, np.nan)
        out = np.empty_like(result)
        out[:, order] = result
        fluid_weight = np.empty_like(wf)
        fluid_weight[order] = wf
        return out, fluid_weight

    # -- what they read -------------------------------------------------------------------------
    def records(self) -> dict:
        """Every reading so far, as arrays (identical on every rank)."""
        out = {"time": np.array(self.times),
               "gauges": {name: np.array(v) for name, v in self.gauge_series.items()},
               "probes": {name: np.array(v).reshape(-1, 2) for name, v in self.probe_series.items()},
               "profiles": self._clock_profiles() if self.clock is not None else self.profile_records,
               "windows": self.window_frames}
        if self.clock is not None:
            out["clock"] = {"crest_at": self.clock.crest_at, "time": self.clock.time, "crest_passage": self.crest_passage(),
                            "eta": np.array(self.clock_series)}
        if self.crest_x.size:
            series = np.array(self.crest_series).reshape(-1, 2)
            out["crest"] = {"eta_max": series[:, 0], "x_of_max": series[:, 1], "x": self.crest_x,
                            "envelope": self.envelope.copy()}
        return out
