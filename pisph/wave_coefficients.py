"""Transmission and reflection of a solitary wave by a structure, from two gauge records.

The incident gauge (upstream, at x_i) sees the incident crest at t_i and, later, what the structure (at
x_s) sends back; the two are told apart in time. With c = sqrt(g (d + H_i)) the solitary wave's celerity
(Rayleigh) at the measured incident height H_i, and w_-, w_+ the times from the crest back and on to
where the incident wave is down to 5 % of H_i (its half-widths):

- the incident crest: the largest sample of the first rise above half the record's largest value;
- incident window: t_i - 2 w_- to t_i + 2 w_+;
- reflected window: the same around t_r = t_i + 2 (x_s - x_i) / c, the return of the crest's reflection
  from the structure's weather face; the records' later waves (the trough a piston leaves when it
  stops, reflections of reflections) fall outside it;
- transmitted window at the downstream gauge (x_t): t < t_t + (x_e - x_t) / c, x_e the downstream end
  (the leading crest and the waves it sheds behind it, before anything the end sends back returns).

Height coefficients K_r = max eta (reflected) / H_i and K_t = max eta (transmitted) / H_i; energy
coefficients from E = int eta^2 dt over each window (a solitary wave's energy flux goes as eta^2 in the
long-wave limit): K_r,E = sqrt(E_r / E_i), K_t,E = sqrt(E_t / E_i), and the share of the incident
energy the structure dissipates, 1 - K_r,E^2 - K_t,E^2.
"""
from __future__ import annotations

import math

import numpy as np


_trapezoid = getattr(np, "trapezoid", None) or np.trapz  # numpy 2 renamed it


def _energy(t: np.ndarray, eta: np.ndarray, mask: np.ndarray) -> float:
    return float(_trapezoid(np.where(mask, eta, 0.0) ** 2, t))


def first_crest(eta: np.ndarray) -> int | None:
    """The largest sample of the first rise above half the record's largest value: the incident wave's crest
    even when a later one (a reflection, a wave sent back by the far end) is larger. None without a rise
    that has fallen back below half (the crest has not passed yet)."""
    top = float(np.max(eta)) if eta.size else 0.0
    if not top > 0:
        return None
    above = eta >= 0.5 * top
    start = int(np.argmax(above))
    below = np.flatnonzero(~above[start:])
    if below.size == 0:
        return None
    end = start + int(below[0])
    return start + int(np.argmax(eta[start:end]))


def coefficients(t: np.ndarray, eta_incident: np.ndarray, eta_transmitted: np.ndarray, x_incident: float,
                 x_transmitted: float, x_structure: float, x_end: float, depth: float,
                 gravity: float) -> dict[str, float | None]:
    """The coefficients of the module docstring; None where a window is not (yet) in the record."""
    t = np.asarray(t, float)
    eta_i = np.nan_to_num(np.asarray(eta_incident, float))
    eta_t = np.nan_to_num(np.asarray(eta_transmitted, float))
    out: dict[str, float | None] = {"incident_height": None, "incident_crest_time": None, "reflection": None,
                                    "transmission": None, "reflection_energy": None, "transmission_energy": None,
                                    "dissipated_energy": None}
    k_i = first_crest(eta_i)
    if k_i is None:
        return out
    height = float(eta_i[k_i])
    out["incident_height"], out["incident_crest_time"] = height, float(t[k_i])
    c = math.sqrt(gravity * (depth + height))
    out["celerity"] = c
    low = np.flatnonzero(eta_i < 0.05 * height)
    before, after = low[low < k_i], low[low > k_i]
    if before.size == 0 or after.size == 0:
        return out
    back, on = t[k_i] - t[before[-1]], t[after[0]] - t[k_i]
    incident = (t >= t[k_i] - 2 * back) & (t <= t[k_i] + 2 * on)
    energy_i = _energy(t, eta_i, incident)
    t_r = t[k_i] + 2 * (x_structure - x_incident) / c
    if t[-1] >= t_r + 2 * on:
        reflected = (t >= t_r - 2 * back) & (t <= t_r + 2 * on)
        out["reflection"] = float(eta_i[reflected].max()) / height
        out["reflection_energy"] = math.sqrt(_energy(t, eta_i, reflected) / energy_i)
    k_t = first_crest(eta_t)
    if k_t is None:
        return out
    transmitted_end = t[k_t] + (x_end - x_transmitted) / c
    if t[-1] >= transmitted_end:
        transmitted = t < transmitted_end
        out["transmission"] = float(eta_t[transmitted].max()) / height
        out["transmission_crest_time"] = float(t[k_t])
        out["transmission_energy"] = math.sqrt(_energy(t, eta_t, transmitted) / energy_i)
    if out["reflection_energy"] is not None and out["transmission_energy"] is not None:
        out["dissipated_energy"] = 1.0 - out["reflection_energy"] ** 2 - out["transmission_energy"] ** 2
    return out


def scene_coefficients(scene, records: dict) -> dict[str, float | None] | None:
    """`coefficients` for a scene with `[instruments.transmission]`, from `InstrumentSet.records()`."""
    spec = scene.instruments.transmission
    if spec is None or records["time"].size < 3:
        return None
    gauges = {g.name: g.x for g in scene.instruments.gauges}
    tank = scene.tank
    return coefficients(records["time"], records["gauges"][spec.incident], records["gauges"][spec.transmitted],
                        gauges[spec.incident], gauges[spec.transmitted], spec.structure_x, tank.x_max,
                        scene.still_water_depth, scene.physics.gravity)
