"""Measured reasons for the thesis's claims that do not hold here (cycling 5.3, rowing 6.2).

Each reason reads the same study summary (and, where it needs a signal, the runs' traces) and
says with numbers why the claim fails, or under which measured condition it would hold.
fessim.thesis.claims pairs each with its claim and its check (fessim.thesis.checks).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Callable

import pandas as pd

from fessim.controllers.presets import PRESETS
from fessim.controllers.rowing_presets import ROWING_PRESETS
from fessim.store.study_folder import StudyFolder
from fessim.thesis.checks import (
    ATTRACTORS,
    BASE,
    BUSHINGS,
    CONSTANTS,
    ENVIRONMENTS,
    QH,
    QHG,
    _increasing,
    error_pairs,
    rowing_value,
    value,
)
from fessim.thesis.claim import Missing

PRESETS_ROWING_OMEGA = {name: ROWING_PRESETS[f"{name}@thesis"].parameters["omega_ref_rad_s"] for name in ("att", "att-osc")}

TORQUE_DAMPING_N_M_S_RAD = 2.0  # the "torque" environment of studies/cycling_thesis.toml


def _fmt(values: dict[str, float], unit: str = "", digits: str = ".3g") -> str:
    return ", ".join(f"{k} {v:{digits}}" for k, v in values.items()) + (f" {unit}" if unit else "")


def _run_key(table: pd.DataFrame, controller: str, environment: str, subject: str = BASE) -> str:
    rows = table[(table.controller == controller) & (table.environment == environment) & (table.subject == subject)]
    if rows.empty:
        raise Missing(f"{controller} / {environment} / {subject}")
    return str(rows.run.iloc[0])


def _trace(study_dir: Path | None, table, controller: str, environment: str, subject: str = BASE) -> pd.DataFrame:
    if study_dir is None:
        raise Missing(f"trace of {controller} / {environment} (no study folder)")
    folder = StudyFolder(study_dir).run(_run_key(table, controller, environment, subject))
    if not folder.has_trace():
        raise Missing(f"trace of {controller} / {environment} / {subject}")
    return folder.trace()


def _equipment(study_dir: Path | None, table) -> str:
    """'fessim equipment, drivetrain 2.0 kg m^2' from a run's scenario.toml."""
    if study_dir is None or table.empty:
        return "this equipment"
    try:
        equipment = StudyFolder(study_dir).run(table.run.iloc[0]).scenario_document().get("equipment", {})
    except FileNotFoundError:
        return "this equipment"
    return f"{equipment.get('preset', 'fessim')} equipment, drivetrain {equipment.get('drivetrain_inertia_kg_m2')} kg m^2"


def _span_deg(window: tuple[float, float]) -> float:
    return (window[1] - window[0]) % 360.0 or 360.0


def _duty(table, controller: str, environment: str, group: str, subject: str = BASE) -> float:
    """Fraction of the run a group is stimulated: mean over nonzero mean."""
    nonzero = value(table, controller, environment, f"stim_nonzero_mean_{group}", subject)
    return value(table, controller, environment, f"stim_mean_{group}", subject) / nonzero if nonzero else 0.0


def overshoot_above_50(t, d):
    values = {f"{c} {e}": value(t, c, e, "overshoot_deg_s") for c in ("qh-manual", "qh-pi1") for e in ENVIRONMENTS}
    low = {k: v for k, v in values.items() if v <= 50}
    text = f"at or below 50 deg/s: {_fmt(low, 'deg/s')}"
    if low and all(k.endswith("torque") for k in low):
        brake = TORQUE_DAMPING_N_M_S_RAD * math.radians(250.0)
        text += (f"; only with torque, whose {TORQUE_DAMPING_N_M_S_RAD:g} N m/(rad/s) damping brakes the crank by "
                 f"{brake:.1f} N m at 250 deg/s as it overshoots; without modifications and with noise every run "
                 "is above 50")
    return text


def pi1_beats_manual_without_modifications(t, d):
    losses = {k: v for k, v in error_pairs(t, "qh-pi1", "qh-manual", ("none",)).items() if v[0] >= v[1]}
    pi1, manual = PRESETS["qh-pi1@thesis"].windows_deg, PRESETS["qh-manual@thesis"].windows_deg
    return ("QH-PI 1 is not better in " + "; ".join(f"{k} ({a:.3g} vs {b:.3g} deg/s)" for k, (a, b) in losses.items())
            + f": Table 5.2's QH-PI 1 windows are narrow (RQ {_span_deg(pi1['RQ']):.0f} deg, RH "
            f"{_span_deg(pi1['RH']):.0f} deg against QH-Manual's {_span_deg(manual['RQ']):.0f} and "
            f"{_span_deg(manual['RH']):.0f}), so its right quadriceps are stimulated in {_duty(t, 'qh-pi1', 'none', 'RQ'):.0%} "
            f"of the control steps against {_duty(t, 'qh-manual', 'none', 'RQ'):.0%}: fewer, harder pushes per turn")


def manual_with_torque_is_smallest(t, d):
    errors = {f"{c} {e}": value(t, c, e, "t1_max_error_deg_s") for c in QH for e in ENVIRONMENTS}
    smaller = {k: v for k, v in errors.items() if v < errors["qh-manual torque"]}
    return (f"QH-Manual with torque {errors['qh-manual torque']:.3g} deg/s (without modifications "
            f"{errors['qh-manual none']:.3g}); smaller: {_fmt(smaller, 'deg/s')}: on this crank the damping does not "
            "steady QH-Manual as it did the thesis's, and QH-PI 2's opposing quadriceps hold the velocity closer")


def pi2_beats_pi1(t, d):
    pairs = error_pairs(t, "qh-pi2", "qh-pi1", ("none", "torque"))
    return "QH-PI 2 not smaller in " + "; ".join(f"{k} ({a:.3g} vs {b:.3g} deg/s)" for k, (a, b) in pairs.items()
                                                  if a >= b)


def opposing_overshoot_below_50(t, d):
    values = {e: value(t, "qh-pi2", e, "overshoot_deg_s") for e in ENVIRONMENTS}
    rise = {e: value(t, "qh-pi2", e, "rise_time_s") for e in ENVIRONMENTS}
    return (f"QH-PI 2 overshoots {_fmt({k: v for k, v in values.items() if v >= 50}, 'deg/s')} after rising in "
            f"{_fmt(rise, 's')}: on {_equipment(d, t)} the opposing quadriceps (gain 0.93) cannot stop the crank "
            "within 50 deg/s")


def pi1_slow_with_torque_pi2_on_target(t, d):
    pi1, pi2 = (value(t, c, "torque", "t2_mean_velocity_deg_s") for c in ("qh-pi1", "qh-pi2"))
    return (f"t2 mean velocity with torque: QH-PI 1 {pi1:.1f} ({'below' if pi1 < 291 else 'not below'} 97 % of 300), "
            f"QH-PI 2 {pi2:.1f} ({'within' if abs(pi2 - 300) < 9 else 'not within'} 3 %)")


def qh_rise_time(t, d):
    values = {f"{c} {e}": value(t, c, e, "rise_time_s") for c in QH for e in ENVIRONMENTS}
    rise = min(values.values())
    reach = 0.8 * math.radians(200.0)
    return (f"from rest the crank gains 80 % of 200 deg/s in {rise:.3f} s at best ({_equipment(d, t)}): "
            f"{reach / rise:.0f} rad/s^2 on average, where 0.04 s needs {reach / 0.04:.0f} rad/s^2: "
            f"{rise / 0.04:.1f} x the torque per unit of inertia this model's legs and crank give at full stimulation")


def qhg_pi_and_pid_no_overshoot(t, d):
    none = {c: value(t, c, "none", "overshoot_deg_s") for c in ("qhg-pi", "qhg-pid")}
    torque = {c: value(t, c, "torque", "overshoot_deg_s") for c in ("qhg-pi", "qhg-pid")}
    rise = {c: value(t, c, "none", "rise_time_s") for c in ("qhg-pi", "qhg-pid")}
    return (f"both overshoot without modifications ({_fmt(none, 'deg/s')}) after rising in {_fmt(rise, 's')}; with "
            f"torque {_fmt(torque, 'deg/s')}: the crank ({_equipment(d, t)}) carries on past 200 deg/s while the "
            "integral term unwinds, and damping shortens that")


def osc_overshoot_below_30(t, d):
    values = {e: value(t, "qhg-pi-osc", e, "overshoot_deg_s") for e in ENVIRONMENTS}
    trace = _trace(d, t, "qhg-pi-osc", "none")
    before = trace[trace.time_s < 20.0]
    peak = math.degrees(before.oscillator_velocity_rad_s.max()) if "oscillator_velocity_rad_s" in before else float("nan")
    return (f"{_fmt({k: v for k, v in values.items() if v >= 30}, 'deg/s')} at or above 30: the oscillator's "
            f"output, which the PI tracks, peaks at {peak:.0f} deg/s before 20 s (reference 200) to catch up the "
            "ideal angle, and the crank follows it")


def fuzzy_high_overshoot(t, d):
    fuzzy = value(t, "qhg-fuzzy", "none", "overshoot_deg_s")
    others = {c: value(t, c, "none", "overshoot_deg_s") for c in ("qhg-pi", "qhg-pid", "qhg-pi-osc")}
    higher = {c: v for c, v in others.items() if v >= fuzzy}
    return (f"QHG-Fuzzy overshoots {fuzzy:.3g} deg/s, but {_fmt(higher, 'deg/s')} overshoot as much or more here "
            "(the thesis has no overshoot for QHG-PI and QHG-PID); the fuzzy controller's u = 1 until the error "
            f"falls below 1/G_e = {math.degrees(1 / 1.3):.0f} deg/s, then its rules brake")


def pid_slowest_rise(t, d):
    values = {f"{c} {e}": value(t, c, e, "rise_time_s") for c in QHG for e in ENVIRONMENTS}
    pid = {k: v for k, v in values.items() if k.startswith("qhg-pid")}
    slowest = max(values, key=values.get)
    return (f"QHG-PID rises in {_fmt(pid, 's')}; {slowest} is slower ({values[slowest]:.3f} s): every QHG controller "
            f"needs {min(values.values()):.3f}-{max(values.values()):.3f} s on this crank ({_equipment(d, t)}), so the "
            "thesis's 0.04-0.06 s against 0.35 s contrast does not appear")


def osc_close_or_better_than_pi(t, d):
    pairs = error_pairs(t, "qhg-pi-osc", "qhg-pi", ("none", "torque"))
    worse = {k: (a, b) for k, (a, b) in pairs.items() if a > 1.1 * b}
    return "QHG-PI+OSC more than 10 % worse in " + "; ".join(
        f"{k} ({a:.3g} vs {b:.3g} deg/s)" for k, (a, b) in worse.items())


def fuzzy_with_torque_misses_reference(t, d):
    v1 = value(t, "qhg-fuzzy", "torque", "t1_mean_velocity_deg_s")
    v2 = value(t, "qhg-fuzzy", "torque", "t2_mean_velocity_deg_s")
    n1 = value(t, "qhg-fuzzy", "none", "t1_mean_velocity_deg_s")
    return (f"with torque it stays {200 - v1:.1f} deg/s ({(200 - v1) / 2:.1f} %) below 200 and {300 - v2:.1f} deg/s "
            f"({(300 - v2) / 3:.1f} %) below 300, against {n1 - 200:+.1f} deg/s off 200 without modifications: with no "
            "integral action the FLC keeps a steady error under load, but one smaller than the 5 % this check "
            "calls missing")


def pid_noisy_errors(t, d):
    pid, pi = (value(t, c, "noise", "t1_max_error_deg_s") for c in ("qhg-pid", "qhg-pi"))
    pid_none = value(t, "qhg-pid", "none", "t1_max_error_deg_s")
    return (f"QHG-PID's t1 maximum error with noise {pid:.3g} deg/s (without {pid_none:.3g}) is not above QHG-PI's "
            f"{pi:.3g}: K_d 0.07 on a 5 deg/s noise changes u by at most 0.07 x 2 x 0.087 / 0.02 = 0.61 per step, "
            "and the FSC clips it to [0, 1]")


def _series(t, metric):
    return {c: [value(t, c, e, metric) for e in BUSHINGS] for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy")}


def _dips(series: dict[str, list[float]], rising: bool) -> str:
    parts = []
    for c, vs in series.items():
        for e, a, b in zip(BUSHINGS[1:], vs, vs[1:]):
            if (b < a) if rising else (b > a):
                parts.append(f"{c} at {e} ({a:.3g} -> {b:.3g})")
    return "; ".join(parts)


def _steadier_at_first_step(series: dict[str, list[float]]) -> list[str]:
    return [c for c, vs in series.items() if vs[1] < vs[0]]


def load_raises(metric: str) -> Callable:
    def reason(t, d):
        series = _series(t, metric)
        text = f"not monotonic: {_dips(series, rising=True)}"
        if metric == "t1_max_error_deg_s":
            rmse = {f"{c} {e}": value(t, c, e, "t1_rmse_deg_s") for c, vs in series.items()
                    for e, a, b in zip(BUSHINGS[1:], vs, vs[1:]) if b < a}
            text += (f"; a maximum error is one sample's extreme, and the falls are of the order of those runs' t1 "
                     f"RMSE ({_fmt(rmse, 'deg/s')})")
        first = _steadier_at_first_step(series)
        if first:
            text += (f"; the largest falls come from no load to 1 N m/(rad/s) ({', '.join(first)}): a little damping "
                     "steadies the unloaded crank's ripple more than it adds load")
        return text
    return reason


def load_lowers_velocity(t, d):
    series = _series(t, "t1_mean_velocity_deg_s")
    ranges = ", ".join(f"{c} {min(vs):.1f}-{max(vs):.1f}" for c, vs in series.items())
    falling = [c for c, vs in series.items() if _increasing(vs[::-1])]
    return (f"not monotonic: {_dips(series, rising=False)}; t1 mean velocity over 0-5 N m/(rad/s): {ranges} deg/s. "
            "The PI-based controllers' integral terms hold 200 deg/s within a degree or two at every damping, so "
            "their order is noise" + (f"; {', '.join(falling)} (no integral action) does fall as the load grows"
                                      if falling else ""))


def pi_no_overshoot_with_load(t, d):
    values = {e: value(t, "qhg-pi", e, "overshoot_deg_s") for e in BUSHINGS}
    lowest = min(values, key=values.get)
    return (f"QHG-PI overshoots {_fmt(values, 'deg/s')}: as without load (the 5.16-5.19 claim) the crank carries on "
            f"past 200 deg/s while the integral term unwinds; the peak is lowest at {lowest}")


def bushing_3_errors(t, d):
    values = {c: value(t, c, "bushing 3", "t1_max_error_deg_s") for c in ("qhg-pi-osc", "qhg-pi", "qhg-fuzzy")}
    best = min(values, key=values.get)
    text = f"{best} has the smallest ({_fmt(values, 'deg/s')})"
    try:
        trace = _trace(d, t, "qhg-pi-osc", "bushing 3")
        window = trace[(trace.time_s >= 14.0) & (trace.time_s <= 19.0)].load_torque_n_m
        text += (f"; the bushing's torque in t1 is {-window.mean():.1f} +- {window.std():.1f} N m (thesis: 'varying "
                 "around 12 N m'), a steady load, so the three errors stay far below the thesis's 108-122 deg/s "
                 "and their order is decided by a few deg/s")
    except Missing:
        pass
    return text


def tall_with_torque_breaks(t, d):
    parts = []
    for c in ("qhg-pi", "qhg-pi-osc"):
        try:
            parts.append(f"{c} completes with t1 mean {value(t, c, 'torque', 't1_mean_velocity_deg_s', '1.90 m'):.0f} "
                         f"deg/s, maximum error {value(t, c, 'torque', 't1_max_error_deg_s', '1.90 m'):.3g} deg/s")
        except Missing:
            parts.append(f"{c}: no completed run")
    return ("; ".join(parts) + ": the 1.90 m model here is the base model scaled (the thesis's own scaled model "
            "and where it broke are not published), and its feet stay on the pedals")


def fuzzy_other_heights_miss_reference(t, d):
    values = {h: value(t, "qhg-fuzzy", "torque", "t1_mean_velocity_deg_s", subject=h) for h in ("1.70 m", "1.90 m")}
    return (f"t1 mean velocity {_fmt(values, 'deg/s', '.1f')}, within 5 % of 200: the saturating FLC pushes at u = 1 "
            f"whenever the error exceeds {math.degrees(1 / 1.3):.0f} deg/s, enough torque for the 2 N m/(rad/s) load "
            "at these heights")


def torque_raises_nonzero_activation(t, d):
    pairs = {f"{c} {h}": (value(t, c, "torque", "stim_nonzero_mean_Q", h), value(t, c, "none", "stim_nonzero_mean_Q", h))
             for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy") for h in ("1.70 m", "1.90 m")}
    small = {k: b and a / b for k, (a, b) in pairs.items() if a <= 1.2 * b}
    return ("torque raises the nonzero average Q stimulation by 20 % or less in "
            + ", ".join(f"{k} (x{r:.2f})" for k, r in small.items())
            + ": these controllers already push hard without load, and with torque they spend more of the "
            "turn stimulating rather than stimulating harder (compare the average, not nonzero, stimulation)")


def fatigue_halves_manual_error(t, d):
    trace = _trace(d, t, "qh-manual", "fatigue T_r 30 s")
    f_max = max(trace[c].max() for c in trace if c.startswith("fatigue_"))
    stim = value(t, "qh-manual", "fatigue T_r 30 s", "stim_mean_Q") / 2
    ratio = (value(t, "qh-manual", "fatigue T_r 30 s", "t1_max_error_deg_s")
             / value(t, "qh-manual", "none", "t1_max_error_deg_s"))
    steady = stim * 30.0 / (stim * 30.0 + 30.0)
    text = (f"f stays below {f_max:.3f} because each group's average stimulation is {stim:.3f}: with T_f = T_r = 30 s "
            f"eq 4.2's steady state u T_r / (u T_r + T_f) is {steady:.3f}, so (1 - f) u barely moves and the error "
            f"ratio is {ratio:.2f}")
    try:
        fast = _trace(d, t, "qh-manual", "fatigue T_f 3 s")
        fast_f = max(fast[c].max() for c in fast if c.startswith("fatigue_"))
        fast_ratio = (value(t, "qh-manual", "fatigue T_f 3 s", "t1_max_error_deg_s")
                      / value(t, "qh-manual", "none", "t1_max_error_deg_s"))
        text += (f"; with T_f = 3 s (run 'fatigue T_f 3 s') f reaches {fast_f:.2f} and the ratio is {fast_ratio:.2f}"
                 + (": even then the error does not halve on this model" if fast_ratio > 0.75 else
                    ": the claim holds under that faster fatigue"))
    except Missing:
        pass
    return text


def fatigue_activation(t, d):
    controllers = ("qh-manual", "qh-pi1", "qh-pi2", "qhg-pi", "qhg-pi-osc", "qhg-fuzzy")
    parts = []
    for c in controllers:
        a, b, e = (value(t, c, env, "stim_mean_Q") for env in ("none", "fatigue T_r 30 s", "fatigue T_r 60 s"))
        if abs(b - a) > 0.15 * a:
            parts.append(f"{c} changes {100 * (b - a) / a:+.0f} % with T_r 30 s")
        if e < b:
            parts.append(f"{c} is lower with T_r 60 s ({e:.4f} < {b:.4f})")
    return ("; ".join(parts) + ": with f below a few percent the controllers' stimulation moves by less than its "
            "own run-to-run variation, so the 60 s and 30 s rest times can order either way")


# Rowing (section 6.2).
def _strokes(t, controllers) -> str:
    return ", ".join(f"{c} {rowing_value(t, c, 'strokes'):.0f}" for c in controllers)


def constant_levels_raise(metric: str) -> Callable:
    def reason(t, d):
        values = {c: rowing_value(t, c, metric) for c in CONSTANTS}
        return (f"not rising: {_fmt(values)}; strokes in 10 s: {_strokes(t, CONSTANTS)}, and the rate is 60 over "
                "the mean time between stroke starts, so with two or three strokes one late start moves it a lot")
    return reason


def att_faster_than_constants(t, d):
    values = {c: rowing_value(t, c, "max_seat_velocity_m_s") for c in ("att", "constant-0.50", "constant-0.75")}
    stim = {c: rowing_value(t, c, "stim_nonzero_mean_Q") for c in values}
    return (f"maximum seat velocity {_fmt(values, 'm/s')}, nonzero average Q {_fmt(stim)}: ATT with Table 6.3's "
            "values drives the quadriceps less hard than a constant 0.75, and the seat's speed follows the push")


def att_fewer_strokes_than_constant_half(t, d):
    return (f"strokes in 10 s: {_strokes(t, ('att', 'constant-0.50'))}; ATT's timing layer paces the stroke at "
            f"omega_ref = {PRESETS_ROWING_OMEGA['att']:.2f} rad/s, "
            f"{PRESETS_ROWING_OMEGA['att'] * 60 / (2 * math.pi):.1f} cycles/min, which constant 0.50 does not beat here")


def att_lower_quadriceps_than_constant_half(t, d):
    att, half = (rowing_value(t, c, "stim_nonzero_mean_Q") for c in ("att", "constant-0.50"))
    return f"ATT's nonzero average Q {att:.3g} against {half:.3g}: its amplitude rises above 0.50 during the push"


def amp_velocity_like_att(t, d):
    att, amp = (rowing_value(t, c, "max_seat_velocity_m_s") for c in ("att", "att-amp"))
    stim = {c: rowing_value(t, c, "stim_nonzero_mean_Q") for c in ("att", "att-amp")}
    return (f"ATT+AMP {amp:.3g} against ATT {att:.3g} m/s ({100 * (amp - att) / att:+.0f} %): the amplitude control "
            f"changes the push (nonzero average Q {_fmt(stim)}), and the seat's speed with it")


def osc_lowest_stimulation(t, d):
    values = {c: (rowing_value(t, c, "stim_nonzero_mean_Q"), rowing_value(t, c, "stim_nonzero_mean_H"))
              for c in CONSTANTS[1:] + ATTRACTORS}
    osc = values["att-osc"]
    lower = {c: qh for c, qh in values.items() if c != "att-osc" and (qh[0] < osc[0] or qh[1] < osc[1])}
    text = (f"ATT+OSC's nonzero average Q/H is {osc[0]:.2f}/{osc[1]:.2f}; lower: "
            + ", ".join(f"{c} {q:.2f}/{h:.2f}" for c, (q, h) in lower.items()))
    if set(lower) == {"att-osc-amp"}:
        text += (": only ATT+OSC+AMP, whose amplitude control (eq 6.10-6.12) scales the same oscillator's "
                 "command down further; ATT+OSC is the lowest of the others")
    return text


def _retuned(t, metric: str, unit: str) -> str:
    """The controlled variation 'att-osc re-tuned' (rowing_thesis.toml), when the study has it."""
    try:
        strokes = rowing_value(t, "att-osc re-tuned", "strokes")
        return (f"; with the values the thesis's GA finds on this model (run 'att-osc re-tuned') ATT+OSC rows "
                f"{strokes:.0f} strokes, {rowing_value(t, 'att-osc re-tuned', metric):.3g} {unit}")
    except Missing:
        return ""


def osc_more_strokes_than_constant_half(t, d):
    rates = {c: rowing_value(t, c, "strokes_per_minute") for c in ("att-osc", "att-osc-amp", "constant-0.50")}
    omega = PRESETS_ROWING_OMEGA["att-osc"]
    period_s = 2 * math.pi / omega
    gaps = {c: 60.0 / r for c, r in rates.items() if r == r and r > 0}
    return (f"{_fmt(rates, 'strokes/min')} (strokes in 10 s: {_strokes(t, rates)}): the coupled oscillator paces the "
            f"seat at omega_ref = {omega:.2f} rad/s, one cycle per {period_s:.2f} s ({60 / period_s:.1f}/min at most), "
            "but stroke starts come " + ", ".join(f"{c} {g:.1f} s" for c, g in gaps.items())
            + f" apart: ATT+OSC's seat reaches the drive only every {gaps.get('att-osc', float('nan')) / period_s:.1f} "
            "oscillator cycles, where constant 0.50 strokes as fast as the legs push it" + _retuned(t, "strokes_per_minute",
                                                                                        "strokes/min"))


def att_and_osc_most_efficient(t, d):
    values = {c: rowing_value(t, c, "efficiency_percent") for c in ATTRACTORS}
    rates = {c: (rowing_value(t, c, "work_rate_w_kg"), rowing_value(t, c, "metabolic_rate_w_kg")) for c in ATTRACTORS}
    best = sorted(values, key=values.get, reverse=True)[:2]
    return (f"the two best are {', '.join(best)} ({_fmt(values, '%')}); work / metabolic rate over 4-9 s (W/kg): "
            + ", ".join(f"{c} {w:.3g}/{m:.3g}" for c, (w, m) in rates.items())
            + f": ATT+OSC rows {_strokes(t, ('att-osc',))} strokes in 10 s against {_strokes(t, ('att', 'att-amp'))}, "
            f"so in that window it does {rates['att-osc'][0] / rates['att'][0]:.2f} x ATT's work for "
            f"{rates['att-osc'][1] / rates['att'][1]:.2f} x its metabolic rate" + _retuned(t, "efficiency_percent", "%"))

