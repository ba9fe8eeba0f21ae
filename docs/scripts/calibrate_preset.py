"""Calibrate the paper preset's unpublished parameters against everything the paper states.

Run from the repository root::

    python docs/scripts/calibrate_preset.py            # scan, report, write the preset
    python docs/scripts/calibrate_preset.py --check    # exit 1 if the preset is not the result

Table 1 leaves open the tyre relaxation lengths σf, σr (eqs 16-18) and the spool gain Kxv,
that is the tilt time constant τ of eq 57. This script scans (σf, σr, τ) on a grid with the
array-native linear model (one numpy pass per block of vehicles, the sweep's own core for
Kδθ), tests every grid point against every constraint the text and the axes of figures 14-23
give (amplitude and phase), reports the feasible set, per reading of ``lateral.tyre_lag``
(``front-only`` is the σr = 0 slice, ``rear-only`` σf = 0, ``both-axles`` the rest), picks one
point by a stated rule and writes it into ``configs/clever-paper.yaml`` (the block between the
``calibrated`` markers).

A constraint no grid point meets is reported and left out of the feasible set: the unpublished
parameters cannot meet it (it is set by Table 1 and the equations; today figures 15 and 17's
±800 N load-transfer axes). The constraints that need the non-linear model (the time histories
of figures 14-19 and 24-31) are not in the scan: each costs seconds per point.
``docs/scripts/paper_reproduction.py`` checks them at the chosen point, row by row.

Why these readings of the figures: MATLAB chose each axis to contain its curves (the figures'
ticks are in our text copy), so a curve of the paper lies inside its axis over the whole
plotted range 0.01-10 Hz; where the text states more ("between 1 and 2 Hz", "never exceed the
demand", "constant ... with a steering gain of 0.4") that is a constraint too.

The rule that chooses: among the feasible points of the preset's reading, the one whose
Kδθ(30 km/h) is nearest the paper's 0.4 (rounded to 0.001, the table's precision); among those,
the one with the largest smallest margin (each constraint's distance from its nearer bound as a
fraction of the bound's width); then the smallest τ, σf, σr (a deterministic tie-break).
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tiltgain import Override, load_config
from tiltgain.design.batch import batch_sweep
from tiltgain.design.schedule import frequency_grid
from tiltgain.linear.closed_loop import closed_loop_response
from tiltgain.linear.controller import lateral_acceleration_demand
from tiltgain.linear.param_set import ParamSet
from tiltgain.linear.response import demand, open_loop
from tiltgain.linear.tilt_actuator import tilt_time_constant
from tiltgain.linear.vehicle_system import model_blocks

ROOT = Path(__file__).resolve().parents[2]
PRESET = ROOT / "configs" / "clever-paper.yaml"
COMMAND = "python docs/scripts/calibrate_preset.py"
V30 = 30 / 3.6
GAINS = (0.2, 0.3, 0.4)
"""The SDTC gains of figures 22-23."""

READING = "front-only"
"""The preset's ``lateral.tyre_lag``: the paper's "third order transfer functions G1 and G2"
(docs/model.md). The scan reports the other readings beside it."""

SIGMA_F = tuple(round(0.025 * i, 3) for i in range(0, 17))        # 0 .. 0.4 m
SIGMA_R = tuple(round(0.05 * i, 3) for i in range(0, 13))         # 0 .. 0.6 m
TAU = tuple(round(0.15 + 0.01 * i, 3) for i in range(0, 21))      # 0.15 .. 0.35 s
"""The grid: relaxation lengths of motorcycle (0.1-0.25 m) and small car tyres (0.3-0.6 m)
with room on both sides, and tilt time constants around figure 12's fit."""


@dataclass(frozen=True)
class Constraint:
    """One statement of the paper as a bound on a number the linear model gives.

    ``value(m)`` takes the metrics of :func:`linear_metrics` (arrays of shape (N,)) and gives
    the constrained number per vehicle; the point meets it when ``lo <= value <= hi``.
    """

    key: str
    what: str
    source: str
    lo: float
    hi: float
    value: Callable[[dict[str, np.ndarray]], np.ndarray]


def _c(key: str, what: str, source: str, lo: float, hi: float, name: str) -> Constraint:
    return Constraint(key, what, source, lo, hi, lambda m: m[name])


CONSTRAINTS: tuple[Constraint, ...] = (
    _c("k30", "Kδθ at 30 km/h (no-rise, 0.01-2 Hz)", "text, sections 6-7: 0.4", 0.38, 0.42,
       "k30"),
    _c("f20_peak", "DTC peak |ay/ayd| [dB]", "fig 20: above the demand, axis top 4 dB",
       0.0, 4.0, "dtc_ay_max_db"),
    _c("f20_freq", "DTC peak |ay/ayd| at [Hz]", "text: between 1 and 2 Hz", 1.0, 2.0,
       "dtc_ay_peak_hz"),
    _c("f20_min", "DTC smallest |ay/ayd| [dB]", "fig 20: axis bottom −4 dB", -4.0, 4.0,
       "dtc_ay_min_db"),
    _c("f20_phase_lo", "DTC ay/ayd phase, lowest [deg]", "fig 20: axis −100..50°", -100.0,
       50.0, "dtc_ay_phase_min"),
    _c("f20_phase_hi", "DTC ay/ayd phase, highest [deg]", "fig 20: axis −100..50°", -100.0,
       50.0, "dtc_ay_phase_max"),
    _c("f21_max", "DTC peak |ΔFz/ayd| [dB]", "fig 21: axis 30..60 dB", 30.0, 60.0,
       "dtc_dfz_max_db"),
    _c("f21_min", "DTC smallest |ΔFz/ayd| [dB]", "fig 21: axis 30..60 dB", 30.0, 60.0,
       "dtc_dfz_min_db"),
    _c("f21_freq", "DTC peak |ΔFz/ayd| at [Hz]", "text: between 1 and 2 Hz", 1.0, 2.0,
       "dtc_dfz_peak_hz"),
    _c("f21_phase_lo", "DTC ΔFz/ayd phase, lowest [deg]", "fig 21: axis −100..200°", -100.0,
       200.0, "dtc_dfz_phase_min"),
    _c("f21_phase_hi", "DTC ΔFz/ayd phase, highest [deg]", "fig 21: axis −100..200°", -100.0,
       200.0, "dtc_dfz_phase_max"),
    *(_c(f"f22_k{k:g}", f"SDTC {k:g}: peak |ay/ayd| [dB]",
         "text: \"never exceed the demand\"; fig 22 axis −20..5 dB", -20.0, 0.0,
         f"k{k:g}_ay_max_db") for k in GAINS),
    _c("f22_min", "figs 22: smallest |ay/ayd| of any line [dB]", "fig 22: axis −20..5 dB",
       -20.0, 5.0, "all_ay_min_db"),
    _c("f22_flat", "SDTC 0.4: rise of |ay/ayd| above DC [dB]",
       "text: \"constant ... with a steering gain of 0.4\"", -0.1, 0.1, "k0.4_ay_rise_db"),
    _c("f22_phase_lo", "fig 22: lowest phase of any line [deg]", "fig 22: axis −200..50°",
       -200.0, 50.0, "all_ay_phase_min"),
    _c("f22_phase_hi", "fig 22: highest phase of any line [deg]", "fig 22: axis −200..50°",
       -200.0, 50.0, "all_ay_phase_max"),
    *(_c(f"f23_k{k:g}", f"SDTC {k:g}: peak |ΔFz/ayd| 0.1-2 Hz / DTC's",
         "text: \"load transfer is also reduced over ... 0.1 - 2Hz\"", 0.0, 0.999,
         f"k{k:g}_dfz_ratio") for k in GAINS),
    _c("f23_max", "fig 23: largest |ΔFz/ayd| of any line [dB]", "fig 23: axis 30..60 dB",
       30.0, 60.0, "all_dfz_max_db"),
    _c("f23_min", "fig 23: smallest |ΔFz/ayd| of any line [dB]", "fig 23: axis 30..60 dB",
       30.0, 60.0, "all_dfz_min_db"),
    _c("f23_phase_lo", "fig 23: lowest phase of any line [deg]", "fig 23: axis −100..200°",
       -100.0, 200.0, "all_dfz_phase_min"),
    _c("f23_phase_hi", "fig 23: highest phase of any line [deg]", "fig 23: axis −100..200°",
       -100.0, 200.0, "all_dfz_phase_max"),
    *(_c(f"f{fig}_amp", f"{case} chirp: peak |{out}| [{unit}] (linear, steady state)",
         f"fig {fig}: axis ±{top:g} {unit}", 0.0, top, f"chirp_{case}_{out}")
      for fig, case, out, top, unit in ((14, "steer", "ay", 2.0, "m/s²"),
                                        (15, "steer", "dfz", 800.0, "N"),
                                        (16, "tilt", "ay", 1.0, "m/s²"),
                                        (17, "tilt", "dfz", 800.0, "N"),
                                        (18, "combined", "ay", 3.0, "m/s²"),
                                        (19, "combined", "dfz", 1500.0, "N"))),
)
"""Every constraint of the scan, in the order of the report. Figures 14-19 enter as the linear
model's steady-state amplitude over the chirps' 0.1-2 Hz (peak gain times the input: ±45° at
the steering wheel, ±10° of tilt demand, the paper's DTC for the combined chirp); the time
histories themselves, and figures 24-31, need the non-linear model and are checked at the
chosen point by docs/scripts/paper_reproduction.py."""

STEER_CHIRP, TILT_CHIRP = np.radians(45.0), np.radians(10.0)
"""Section 5's chirp amplitudes [rad]: steering wheel, tilt demand."""


def _db(x: np.ndarray) -> np.ndarray:
    return 20.0 * np.log10(np.abs(x))


def phase_deg(x: np.ndarray) -> np.ndarray:
    """Phase [deg] unwrapped along the last (frequency) axis from its value at the lowest
    frequency, taken in (−180, 180] — how a Bode plot that starts at DC draws it."""
    return np.degrees(np.unwrap(np.angle(x), axis=-1))


def xv_for_tau(h, tau: np.ndarray) -> np.ndarray:
    """Kxv [1/rad] that gives the tilt time constant ``tau`` [s] of eq 57 (τ ∝ 1/Kxv)."""
    return h.K_xv * tilt_time_constant(h) / np.asarray(tau, dtype=float)


def linear_metrics(config, params: ParamSet) -> dict[str, np.ndarray]:
    """The numbers the constraints bound, for every vehicle of ``params`` at 30 km/h.

    Figures 20-23 on their own axis, 0.01-10 Hz at the sweep's grid density, under the
    paper's kinematic law (the preset's); Kδθ(30 km/h) from the sweep core itself
    (:func:`~tiltgain.design.batch.batch_sweep`, the preset's criterion and band). NaN where a
    vehicle is unstable (it then meets no constraint).
    """
    s = config.sweep
    f = frequency_grid(s.plot_band, s.points_per_decade)
    cl = closed_loop_response(params, [V30], f, law="kinematic")
    a0, a1 = cl.ay_dtc[:, 0], cl.ay_per_gain[:, 0]
    d0, d1 = cl.dfz_dtc[:, 0], cl.dfz_per_gain[:, 0]
    ay_dc = np.abs(cl.ay_steady[:, 0])
    principal = (f >= 0.1) & (f <= 2.0)
    m: dict[str, np.ndarray] = {}
    with np.errstate(all="ignore"):
        ay, dfz = _db(a0), _db(d0)
        m["dtc_ay_max_db"] = ay.max(axis=1)
        m["dtc_ay_min_db"] = ay.min(axis=1)
        m["dtc_ay_peak_hz"] = f[np.argmax(ay, axis=1)]
        m["dtc_dfz_max_db"] = dfz.max(axis=1)
        m["dtc_dfz_min_db"] = dfz.min(axis=1)
        m["dtc_dfz_peak_hz"] = f[np.argmax(dfz, axis=1)]
        pa, pd = phase_deg(a0), phase_deg(d0)
        m["dtc_ay_phase_min"], m["dtc_ay_phase_max"] = pa.min(axis=1), pa.max(axis=1)
        m["dtc_dfz_phase_min"], m["dtc_dfz_phase_max"] = pd.min(axis=1), pd.max(axis=1)
        lines_ay, lines_dfz = [a0], [d0]
        dtc_principal = np.abs(d0)[:, principal].max(axis=1)
        for k in GAINS:
            ak, dk = a0 + k * a1, d0 + k * d1
            lines_ay.append(ak)
            lines_dfz.append(dk)
            m[f"k{k:g}_ay_max_db"] = _db(ak).max(axis=1)
            m[f"k{k:g}_ay_rise_db"] = _db(ak).max(axis=1) - _db(ay_dc)
            m[f"k{k:g}_dfz_ratio"] = np.abs(dk)[:, principal].max(axis=1) / dtc_principal
        all_ay, all_dfz = np.stack(lines_ay), np.stack(lines_dfz)
        m["all_ay_min_db"] = _db(all_ay).min(axis=(0, 2))
        m["all_dfz_max_db"] = _db(all_dfz).max(axis=(0, 2))
        m["all_dfz_min_db"] = _db(all_dfz).min(axis=(0, 2))
        pa, pd = phase_deg(all_ay), phase_deg(all_dfz)
        m["all_ay_phase_min"], m["all_ay_phase_max"] = pa.min(axis=(0, 2)), pa.max(axis=(0, 2))
        m["all_dfz_phase_min"] = pd.min(axis=(0, 2))
        m["all_dfz_phase_max"] = pd.max(axis=(0, 2))
    ol = open_loop(model_blocks(params, np.array([V30])), f)
    chirp = (f >= 0.1) & (f <= 2.0)
    kdd, ktd = demand(params, ol.blocks.speeds, "kinematic", ol.lateral_dc)
    to_ayd = lateral_acceleration_demand(1.0, V30, params.base)   # eq 5, per rad of δw
    ay_dtc = ol.g1 * kdd[..., None] + ol.g2t * ktd[..., None]    # ay per ayd, Kδθ = 0
    inputs = {"steer": (ol.g1 * params.controller.R_w[..., None], 0.0, STEER_CHIRP),
              "tilt": (ol.g2t, 1.0, TILT_CHIRP),
              "combined": (ay_dtc * to_ayd, ktd[..., None] * to_ayd, STEER_CHIRP)}
    for case, (ay_per_input, theta_d_per_input, amplitude) in inputs.items():
        # ay per input, and ΔFz = a·ay + T·G3·G6·θd (OpenLoop.load, tilt_load)
        dfz = ol.load * ay_per_input + ol.tilt_load * theta_d_per_input
        m[f"chirp_{case}_ay"] = (np.abs(ay_per_input)[..., chirp].max(axis=-1)
                                 * amplitude)[:, 0]
        m[f"chirp_{case}_dfz"] = (np.abs(dfz)[..., chirp].max(axis=-1) * amplitude)[:, 0]
    sweep30 = batch_sweep(config, params, with_dfz=False, policy="fail")
    j = int(np.argmin(np.abs(sweep30.speeds - V30)))
    ok = sweep30.status_text()[:, j] == "ok"
    m["k30"] = np.where(ok, sweep30.K_dtheta[:, j], np.nan)
    stable = np.asarray(cl.stable[:, 0])
    return {k: np.where(stable, v, np.nan) for k, v in m.items()}


@dataclass(frozen=True)
class Scan:
    """The grid, its metrics and which constraints each point meets.

    Attributes
    ----------
    sigma_f, sigma_r, tau : ndarray
        The points [m, m, s], shape (N,).
    metrics : dict
        :func:`linear_metrics`.
    meets : ndarray of bool
        Shape (N, len(CONSTRAINTS)).
    """

    sigma_f: np.ndarray
    sigma_r: np.ndarray
    tau: np.ndarray
    metrics: dict[str, np.ndarray]
    meets: np.ndarray

    @property
    def reachable(self) -> np.ndarray:
        """Constraints some grid point meets, shape (len(CONSTRAINTS),). One that no point
        meets is beyond the unpublished parameters (set by Table 1 and the model's equations):
        the scan reports it and leaves it out of the feasible set."""
        return self.meets.any(axis=0)

    @property
    def feasible(self) -> np.ndarray:
        """Points meeting every reachable constraint, shape (N,)."""
        return self.meets[:, self.reachable].all(axis=1)

    def reading(self, name: str) -> np.ndarray:
        """Points that belong to a ``lateral.tyre_lag`` reading: ``front-only`` σr = 0 (σf > 0),
        ``rear-only`` σf = 0 (σr > 0), ``both-axles`` both > 0."""
        f, r = self.sigma_f > 0, self.sigma_r > 0
        return {"front-only": f & ~r, "rear-only": ~f & r, "both-axles": f & r}[name]

    def margin(self) -> np.ndarray:
        """Smallest normalised margin over the constraints, shape (N,) (< 0 where one fails)."""
        cols = []
        for c, ok in zip(CONSTRAINTS, self.reachable, strict=True):
            if not ok:
                continue
            v = c.value(self.metrics)
            cols.append(np.minimum(v - c.lo, c.hi - v) / (c.hi - c.lo))
        return np.nan_to_num(np.min(np.stack(cols, axis=1), axis=1), nan=-np.inf)


def scan(config=None, sigma_f: Sequence[float] = SIGMA_F, sigma_r: Sequence[float] = SIGMA_R,
         tau: Sequence[float] = TAU) -> Scan:
    """Every (σf, σr, τ) of the grid against every constraint.

    ``config``: the vehicle the grid varies (default: the preset with ``lateral.tyre_lag:
    both-axles``, so that σr = 0 and σf = 0 give the one-axle readings exactly).
    """
    if config is None:
        config = preset_config("both-axles")
    F, R, T = np.meshgrid(np.asarray(sigma_f, float), np.asarray(sigma_r, float),
                          np.asarray(tau, float), indexing="ij")
    F, R, T = F.ravel(), R.ravel(), T.ravel()
    params = ParamSet.from_values(config.vehicle, {
        "lateral.sigma_f": F, "lateral.sigma_r": R,
        "hydraulics.K_xv": xv_for_tau(config.vehicle.hydraulics, T)})
    metrics = linear_metrics(config, params)
    meets = np.stack([(c.value(metrics) >= c.lo) & (c.value(metrics) <= c.hi)
                      for c in CONSTRAINTS], axis=1)
    return Scan(F, R, T, metrics, meets)


def preset_config(reading: str | None = None, extra: Sequence[Override] = ()):
    """The paper preset at 30 km/h only (the calibration's one speed), with ``reading`` as its
    ``lateral.tyre_lag`` if given."""
    ov = [Override("sweep.speeds", "30 km/h", "calibration"), *extra]
    if reading is not None:
        ov.append(Override("lateral.tyre_lag", reading, "calibration"))
    return load_config(PRESET, ov)


def choose(s: Scan, reading: str = READING) -> int:
    """Index of the chosen point (the module docstring's rule); ValueError if none is
    feasible in ``reading``."""
    idx = np.flatnonzero(s.feasible & s.reading(reading))
    if idx.size == 0:
        raise ValueError(f"no feasible point in reading {reading}")
    dist = np.round(np.abs(s.metrics["k30"][idx] - 0.4), 3)
    margin = s.margin()[idx]
    order = np.lexsort((s.sigma_r[idx], s.sigma_f[idx], s.tau[idx], -margin, dist))
    return int(idx[order[0]])


# --------------------------------------------------------------------------------------------
# The preset block

BEGIN = "# >>> calibrated by docs/scripts/calibrate_preset.py: do not edit by hand"
END = "# <<< calibrated"


def preset_block(s: Scan, i: int, reading: str = READING) -> str:
    """The YAML the script writes into the preset for point ``i``."""
    h = preset_config(reading).vehicle.hydraulics
    xv = float(xv_for_tau(h, s.tau[i]))
    n_feas = int(np.count_nonzero(s.feasible & s.reading(reading)))
    why = (f"calibrated ({COMMAND}): of {s.sigma_f.size} grid points, {n_feas} meet all "
           f"{int(s.reachable.sum())} reachable constraints (of {len(CONSTRAINTS)}) of figures "
           f"14-23 and the text under {reading}; this one has K_dtheta(30 km/h) nearest 0.4, "
           "then the largest margin")
    lagged, unused = {"front-only": ("sigma_f", "sigma_r"), "rear-only": ("sigma_r", "sigma_f"),
                      "both-axles": (None, None)}[reading]
    base = load_config(PRESET.parent / "clever.yaml").vehicle.lateral
    lines = [BEGIN, "lateral:",
             f"  tyre_lag: {reading}                     # the paper's \"third order G1 and "
             "G2\": docs/model.md"]
    for name in ("sigma_f", "sigma_r"):
        value = s.sigma_f[i] if name == "sigma_f" else s.sigma_r[i]
        if name == unused:      # keep the default's value, marked as unused
            lines += [f"  {name}:", f"    value: {getattr(base, name):g} m",
                      f"    assumed: >-\n      not used under tyre_lag {reading} (that axle is "
                      "not lagged); the default file's value, kept for --set "
                      "lateral.tyre_lag=both-axles"]
        elif name == lagged or lagged is None:
            lines += [f"  {name}:", f"    value: {value:g} m", f"    assumed: >-\n      {why}"]
    lines += ["hydraulics:",
              "  actuator: first-order                    # eq 57, the paper's design model "
              "(section 3.4); clever.yaml designs on coupled",
              "  K_xv:", f"    value: {xv:.6g} 1/rad",
              f"    assumed: >-\n      tau = {s.tau[i]:g} s of eq 57 with K_q above; {why}",
              END]
    return "\n".join(lines) + "\n"


def write_preset(block: str, path: Path = PRESET) -> bool:
    """Replace the calibrated block of ``path`` (appended if missing); True if it changed."""
    text = path.read_text(encoding="utf-8")
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END) + r"\n", re.S)
    new = pattern.sub(lambda _: block, text) if pattern.search(text) else \
        text.rstrip("\n") + "\n\n" + block
    if new != text:
        path.write_text(new, encoding="utf-8")
    return new != text


# --------------------------------------------------------------------------------------------
# The report


def report(s: Scan, i: int) -> str:
    """The feasible set per reading and the chosen point, as text."""
    out = [f"grid: σf {len(set(s.sigma_f))} values {min(s.sigma_f):g}-{max(s.sigma_f):g} m, "
           f"σr {len(set(s.sigma_r))} values {min(s.sigma_r):g}-{max(s.sigma_r):g} m, "
           f"τ {len(set(s.tau))} values {min(s.tau):g}-{max(s.tau):g} s "
           f"({s.sigma_f.size} points); {len(CONSTRAINTS)} constraints", ""]
    out.append("points meeting each constraint (of the grid):")
    for j, c in enumerate(CONSTRAINTS):
        out.append(f"  {c.key:<14} {np.count_nonzero(s.meets[:, j]):>5}  "
                   f"[{c.lo:g}, {c.hi:g}]  {c.what}  ({c.source})")
    out.append("")
    beyond = [c.key for c, ok in zip(CONSTRAINTS, s.reachable, strict=True) if not ok]
    if beyond:
        out += [f"met by no grid point, so beyond σf, σr, τ and left out of feasibility: "
                f"{', '.join(beyond)}", ""]
    for name in ("front-only", "rear-only", "both-axles"):
        sel = s.reading(name)
        feas = s.feasible & sel
        n = int(np.count_nonzero(feas))
        line = f"{name:<11} {n:>4} feasible of {int(np.count_nonzero(sel))}"
        if n:
            k = s.metrics["k30"][feas]
            line += (f": σf {s.sigma_f[feas].min():g}-{s.sigma_f[feas].max():g} m, "
                     f"σr {s.sigma_r[feas].min():g}-{s.sigma_r[feas].max():g} m, "
                     f"τ {s.tau[feas].min():g}-{s.tau[feas].max():g} s, "
                     f"K(30) {k.min():.3f}-{k.max():.3f}")
        else:
            best = int(np.argmax(np.where(sel, s.meets.sum(axis=1), -1)))
            failed = [c.key for c, ok, r in zip(CONSTRAINTS, s.meets[best], s.reachable,
                                                strict=True) if r and not ok]
            line += (f"; at best {int(s.meets[best].sum())} of {len(CONSTRAINTS)} met, "
                     f"missing {', '.join(failed)}")
        out.append(line)
    out += ["", f"chosen ({READING}): σf = {s.sigma_f[i]:g} m, τ = {s.tau[i]:g} s "
            f"(σr not used); rule: K(30) nearest 0.4, then the largest smallest margin "
            f"({s.margin()[i]:.3f})"]
    for c in CONSTRAINTS:
        v = float(c.value(s.metrics)[i])
        mark = "" if c.lo <= v <= c.hi else "  NOT MET (beyond the grid)"
        out.append(f"  {c.key:<14} {v:9.3f}  in [{c.lo:g}, {c.hi:g}]{mark}")
    return "\n".join(out)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="do not write; exit 1 if the preset differs from the calibration")
    args = ap.parse_args(argv)
    s = scan()
    i = choose(s)
    print(report(s, i))
    block = preset_block(s, i)
    if args.check:
        text = PRESET.read_text(encoding="utf-8")
        if block not in text:
            print(f"{PRESET.relative_to(ROOT)} is not the calibration's result: run {COMMAND}")
            return 1
        print(f"{PRESET.relative_to(ROOT)} holds the calibration's result")
        return 0
    changed = write_preset(block)
    print(f"{'wrote' if changed else 'unchanged:'} {PRESET.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
