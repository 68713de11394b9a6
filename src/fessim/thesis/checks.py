"""The checks of the thesis's claims about its cycling (section 5.3) and rowing (6.2) studies, and
the summary readers they and the reasons share.

Each check computes from a study summary the value measured here and whether the claim holds on
this project's model; fessim.thesis.claims pairs it with its claim and its reason.
"""

from __future__ import annotations

from typing import Callable

import pandas as pd

from fessim.thesis.claim import Missing

BASE = "1.80 m"
QH = ("qh-manual", "qh-pi1", "qh-pi2")
QHG = ("qhg-pi", "qhg-pid", "qhg-fuzzy", "qhg-pi-osc")
ENVIRONMENTS = ("none", "noise", "torque")
BUSHINGS = ("none", "bushing 1", "bushing 2", "bushing 3", "bushing 4", "bushing 5")


def value(table: pd.DataFrame, controller: str, environment: str, metric: str, subject: str = BASE) -> float:
    """One metric of one completed run of the summary; Missing otherwise."""
    run = f"{controller} / {environment} / {subject}"
    rows = table[(table.controller == controller) & (table.environment == environment) & (table.subject == subject)]
    if rows.empty:
        raise Missing(f"run {run} is not in the study")
    completed = rows[rows.status == "completed"]
    if completed.empty:
        raise Missing(f"run {run} {rows.status.iloc[0]}")
    if metric not in completed or pd.isna(completed[metric].iloc[0]):
        raise Missing(f"{metric} of {run} not measured: is the run shorter than the metric's window?")
    return float(completed[metric].iloc[0])


def status(table: pd.DataFrame, controller: str, environment: str, subject: str) -> str:
    rows = table[(table.controller == controller) & (table.environment == environment) & (table.subject == subject)]
    if rows.empty:
        raise Missing(f"{controller} / {environment} / {subject}")
    return str(rows.status.iloc[0])


def _fmt(values: dict[str, float], unit: str) -> str:
    return ", ".join(f"{k} {v:.3g}" for k, v in values.items()) + f" {unit}"


def error_pairs(t, controller: str, other: str, environments: tuple[str, ...]) -> dict[str, tuple[float, float]]:
    """(controller's, other's) steady-state maximum error and RMSE (deg/s) in t1 and t2, keyed
    'environment window measure' ('window measure' when one environment is asked for)."""
    named = len(environments) > 1
    return {(f"{e} " if named else "") + f"{w} {m}": (value(t, controller, e, f"{w}_{m}"), value(t, other, e, f"{w}_{m}"))
            for e in environments for w in ("t1", "t2") for m in ("max_error_deg_s", "rmse_deg_s")}


def overshoot_above_50(t):
    values = {f"{c} {e}": value(t, c, e, "overshoot_deg_s") for c in ("qh-manual", "qh-pi1") for e in ENVIRONMENTS}
    return _fmt(values, "deg/s"), all(v > 50 for v in values.values())


def pi1_beats_manual_without_modifications(t):
    pairs = error_pairs(t, "qh-pi1", "qh-manual", ("none",))
    return ("; ".join(f"{k}: PI 1 {a:.3g} vs Manual {b:.3g} deg/s" for k, (a, b) in pairs.items()),
            all(a < b for a, b in pairs.values()))


def manual_with_torque_is_smallest(t):
    errors = {f"{c} {e}": value(t, c, e, "t1_max_error_deg_s") for c in QH for e in ENVIRONMENTS}
    smallest = min(errors, key=errors.get)
    return (f"QH-Manual torque t1 max error {errors['qh-manual torque']:.3g} deg/s, RMSE "
            f"{value(t, 'qh-manual', 'torque', 't1_rmse_rad_s'):.3g} rad/s (thesis 3.31 deg/s, 0.03 rad/s); "
            f"smallest: {smallest} {errors[smallest]:.3g}", smallest == "qh-manual torque")


def pi2_beats_pi1(t):
    pairs = error_pairs(t, "qh-pi2", "qh-pi1", ("none", "torque"))
    wins = sum(a < b for a, b in pairs.values())
    return f"QH-PI 2 smaller in {wins} of {len(pairs)} comparisons", wins == len(pairs)


def opposing_overshoot_below_50(t):
    values = {e: value(t, "qh-pi2", e, "overshoot_deg_s") for e in ENVIRONMENTS}
    return "QH-PI 2 " + _fmt(values, "deg/s"), all(v < 50 for v in values.values())


def qh_rise_time(t):
    values = {f"{c} {e}": value(t, c, e, "rise_time_s") for c in QH for e in ENVIRONMENTS}
    return f"{min(values.values()):.3f}-{max(values.values()):.3f} s", max(values.values()) <= 0.065


def pi1_slow_with_torque_pi2_on_target(t):
    pi1 = value(t, "qh-pi1", "torque", "t2_mean_velocity_deg_s")
    pi2 = value(t, "qh-pi2", "torque", "t2_mean_velocity_deg_s")
    return (f"t2 mean velocity with torque: QH-PI 1 {pi1:.1f}, QH-PI 2 {pi2:.1f} deg/s",
            pi1 < 0.97 * 300 and abs(pi2 - 300) < 0.03 * 300)


def qhg_pi_and_pid_no_overshoot(t):
    values = {c: value(t, c, "none", "overshoot_deg_s") for c in ("qhg-pi", "qhg-pid")}
    return _fmt(values, "deg/s") + " (none)", all(v < 5 for v in values.values())


def osc_overshoot_below_30(t):
    values = {e: value(t, "qhg-pi-osc", e, "overshoot_deg_s") for e in ENVIRONMENTS}
    return "QHG-PI+OSC " + _fmt(values, "deg/s"), all(v < 30 for v in values.values())


def fuzzy_high_overshoot(t):
    fuzzy = value(t, "qhg-fuzzy", "none", "overshoot_deg_s")
    others = {c: value(t, c, "none", "overshoot_deg_s") for c in ("qhg-pi", "qhg-pid", "qhg-pi-osc")}
    return f"QHG-Fuzzy {fuzzy:.3g}; " + _fmt(others, "deg/s"), fuzzy > max(others.values())


def pid_slowest_rise(t):
    values = {f"{c} {e}": value(t, c, e, "rise_time_s") for c in QHG for e in ENVIRONMENTS}
    slowest = max(values, key=values.get)
    return (f"slowest: {slowest} {values[slowest]:.3f} s (thesis: QHG-PID torque 0.35 s); others from "
            f"{min(values.values()):.3f} s", slowest.startswith("qhg-pid"))


def osc_close_or_better_than_pi(t):
    pairs = error_pairs(t, "qhg-pi-osc", "qhg-pi", ("none", "torque"))
    close = sum(a <= 1.1 * b for a, b in pairs.values())
    return f"QHG-PI+OSC within 10 % of or below QHG-PI in {close} of {len(pairs)}", close == len(pairs)


def fuzzy_with_torque_misses_reference(t):
    v1 = value(t, "qhg-fuzzy", "torque", "t1_mean_velocity_deg_s")
    v2 = value(t, "qhg-fuzzy", "torque", "t2_mean_velocity_deg_s")
    return f"t1 {v1:.1f} deg/s (200), t2 {v2:.1f} deg/s (300)", v1 < 0.95 * 200 or v2 < 0.95 * 300


def pid_noisy_errors(t):
    pid = value(t, "qhg-pid", "noise", "t1_max_error_deg_s")
    pi = value(t, "qhg-pi", "noise", "t1_max_error_deg_s")
    return f"t1 max error with noise: QHG-PID {pid:.3g}, QHG-PI {pi:.3g} deg/s", pid > pi


def _increasing(values: list[float]) -> bool:
    return all(b >= a for a, b in zip(values, values[1:]))


def load_raises(metric: str, unit: str) -> Callable:
    def check(t):
        series = {c: [value(t, c, e, metric) for e in BUSHINGS] for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy")}
        text = "; ".join(f"{c}: " + " -> ".join(f"{v:.3g}" for v in vs) for c, vs in series.items())
        return f"{text} {unit} (0-5 N m/(rad/s))", all(_increasing(vs) for vs in series.values())
    return check


def load_lowers_velocity(t):
    series = {c: [value(t, c, e, "t1_mean_velocity_deg_s") for e in BUSHINGS] for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy")}
    text = "; ".join(f"{c}: " + " -> ".join(f"{v:.0f}" for v in vs) for c, vs in series.items())
    return f"t1 mean velocity {text} deg/s", all(_increasing(vs[::-1]) for vs in series.values())


def pi_no_overshoot_with_load(t):
    values = {e: value(t, "qhg-pi", e, "overshoot_deg_s") for e in BUSHINGS[1:]}
    return "QHG-PI " + _fmt(values, "deg/s"), all(v < 5 for v in values.values())


def bushing_3_errors(t):
    values = {c: value(t, c, "bushing 3", "t1_max_error_deg_s") for c in ("qhg-pi-osc", "qhg-pi", "qhg-fuzzy")}
    return (_fmt(values, "deg/s") + " (thesis 108.57, 122.04, 121.61)",
            values["qhg-pi-osc"] < min(values["qhg-pi"], values["qhg-fuzzy"]))


def tall_with_torque_breaks(t):
    states = {c: status(t, c, "torque", "1.90 m") for c in ("qhg-pi", "qhg-pi-osc")}
    return ", ".join(f"{c} (1.90 m, torque): {s}" for c, s in states.items()), all(s == "failed" for s in states.values())


def fuzzy_other_heights_miss_reference(t):
    values = {h: value(t, "qhg-fuzzy", "torque", "t1_mean_velocity_deg_s", subject=h) for h in ("1.70 m", "1.90 m")}
    return "QHG-Fuzzy torque t1 mean velocity " + _fmt(values, "deg/s"), all(v < 0.95 * 200 for v in values.values())


def torque_raises_nonzero_activation(t):
    pairs = {f"{c} {h}": (value(t, c, "torque", "stim_nonzero_mean_Q", h), value(t, c, "none", "stim_nonzero_mean_Q", h))
             for c in ("qhg-pi", "qhg-pi-osc", "qhg-fuzzy") for h in ("1.70 m", "1.90 m")}
    return ("; ".join(f"{k}: {a:.2f} vs {b:.2f}" for k, (a, b) in pairs.items()),
            all(a > 1.2 * b for a, b in pairs.values()))


def fatigue_halves_manual_error(t):
    ratio = value(t, "qh-manual", "fatigue T_r 30 s", "t1_max_error_deg_s") / value(t, "qh-manual", "none", "t1_max_error_deg_s")
    return f"QH-Manual t1 max error with fatigue (T_r 30 s) / without: {ratio:.2f}", ratio < 0.75


def fatigue_activation(t):
    controllers = ("qh-manual", "qh-pi1", "qh-pi2", "qhg-pi", "qhg-pi-osc", "qhg-fuzzy")
    means = {c: [value(t, c, e, "stim_mean_Q") for e in ("none", "fatigue T_r 30 s", "fatigue T_r 60 s")]
             for c in controllers}
    text = "; ".join(f"{c}: {a:.3f}/{b:.3f}/{d:.3f}" for c, (a, b, d) in means.items())
    holds = all(abs(b - a) <= 0.15 * a and d >= b for a, b, d in means.values())
    return f"average Q stimulation none/T_r 30/T_r 60: {text}", holds


ROWING = "base"
CONSTANTS = ("constant-0.25", "constant-0.50", "constant-0.75")
ATTRACTORS = ("att", "att-amp", "att-osc", "att-osc-amp")


def rowing_value(t, controller: str, metric: str) -> float:
    return value(t, controller, "none", metric, subject=ROWING)


def constant_levels_raise(metric: str, unit: str, thesis: str) -> Callable:
    def check(t):
        values = {c: rowing_value(t, c, metric) for c in CONSTANTS}
        return _fmt(values, unit) + f" (thesis {thesis})", _increasing(list(values.values()))
    return check


def att_faster_than_constants(t):
    att = rowing_value(t, "att", "max_seat_velocity_m_s")
    constants = {c: rowing_value(t, c, "max_seat_velocity_m_s") for c in ("constant-0.50", "constant-0.75")}
    return f"ATT {att:.3g}; " + _fmt(constants, "m/s"), att > max(constants.values())


def att_fewer_strokes_than_constant_half(t):
    att, half = (rowing_value(t, c, "strokes_per_minute") for c in ("att", "constant-0.50"))
    return f"ATT {att:.3g}, constant-0.50 {half:.3g} strokes/min", att < half


def att_lower_quadriceps_than_constant_half(t):
    att, half = (rowing_value(t, c, "stim_nonzero_mean_Q") for c in ("att", "constant-0.50"))
    return f"nonzero average Q: ATT {att:.3g}, constant-0.50 {half:.3g}", att < half


def amp_velocity_like_att(t):
    att, amp = (rowing_value(t, c, "max_seat_velocity_m_s") for c in ("att", "att-amp"))
    return f"ATT {att:.3g}, ATT+AMP {amp:.3g} m/s", abs(amp - att) <= 0.1 * att


def osc_lowest_stimulation(t):
    values = {c: (rowing_value(t, c, "stim_nonzero_mean_Q"), rowing_value(t, c, "stim_nonzero_mean_H"))
              for c in CONSTANTS[1:] + ATTRACTORS}
    text = "; ".join(f"{c} {q:.2f}/{h:.2f}" for c, (q, h) in values.items())
    osc = values["att-osc"]
    return (f"nonzero average Q/H: {text} (thesis ATT+OSC 0.23/0.29)",
            all(osc[0] <= q and osc[1] <= h for q, h in values.values()))


def osc_more_strokes_than_constant_half(t):
    values = {c: rowing_value(t, c, "strokes_per_minute") for c in ("att-osc", "att-osc-amp", "constant-0.50")}
    return _fmt(values, "strokes/min"), min(values["att-osc"], values["att-osc-amp"]) > values["constant-0.50"]


def att_and_osc_most_efficient(t):
    values = {c: rowing_value(t, c, "efficiency_percent") for c in ATTRACTORS}
    best_two = sorted(values, key=values.get, reverse=True)[:2]
    return _fmt(values, "% (4-9 s)"), set(best_two) == {"att", "att-osc"}
