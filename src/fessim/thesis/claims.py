"""The thesis's claims about its cycling (section 5.3) and rowing (6.2) studies, each with its check
(fessim.thesis.checks) and its measured reason (fessim.thesis.claim_reasons); checking them on a
study, and the claim-by-claim tables in Markdown and HTML.
"""

from __future__ import annotations

import html
from pathlib import Path

import pandas as pd

from fessim.thesis import checks
from fessim.thesis import claim_reasons as reasons
from fessim.thesis.claim import Claim, ClaimResult

CLAIMS: list[Claim] = [
    Claim("5.10-5.12", "QH-Manual and QH-PI 1 overshoot more than 50 deg/s in all simulations",
     checks.overshoot_above_50, reasons.overshoot_above_50),
    Claim("5.12", "Without modifications QH-PI 1 has smaller maximum errors and RMSEs than QH-Manual in t1 and t2",
     checks.pi1_beats_manual_without_modifications, reasons.pi1_beats_manual_without_modifications),
    Claim("5.12", "QH-Manual with torque has the smallest maximum errors and RMSEs (3.31 deg/s, 0.03 rad/s in t1)",
     checks.manual_with_torque_is_smallest, reasons.manual_with_torque_is_smallest),
    Claim("5.13-5.15", "QH-PI 2 has smaller maximum errors and RMSEs than QH-PI 1, without modifications and with torque",
     checks.pi2_beats_pi1, reasons.pi2_beats_pi1),
    Claim("5.13-5.15", "Opposing muscles (QH-PI 2) reduce the overshoot below 50 deg/s",
     checks.opposing_overshoot_below_50, reasons.opposing_overshoot_below_50),
    Claim("5.12, 5.15", "Rise time is 0.04 s for QH controllers (0.06 s for QH-PI 2 with noise)",
     checks.qh_rise_time, reasons.qh_rise_time),
    Claim("5.13", "With torque, QH-PI 1's t2 mean velocity stays below 300 deg/s while QH-PI 2's is near it",
     checks.pi1_slow_with_torque_pi2_on_target, reasons.pi1_slow_with_torque_pi2_on_target),
    Claim("5.16-5.19", "QHG-PI and QHG-PID have no overshoot",
     checks.qhg_pi_and_pid_no_overshoot, reasons.qhg_pi_and_pid_no_overshoot),
    Claim("5.16, 5.19", "QHG-PI+OSC has a modest overshoot below 30 deg/s",
     checks.osc_overshoot_below_30, reasons.osc_overshoot_below_30),
    Claim("5.17, 5.19", "QHG-Fuzzy has a high overshoot", checks.fuzzy_high_overshoot, reasons.fuzzy_high_overshoot),
    Claim("5.19", "QHG-PID has the longest rise time (0.35 s with torque); the others 0.04-0.06 s",
     checks.pid_slowest_rise, reasons.pid_slowest_rise),
    Claim("5.19", "QHG-PI+OSC has close or better maximum errors and RMSEs than QHG-PI without modifications and with torque",
     checks.osc_close_or_better_than_pi, reasons.osc_close_or_better_than_pi),
    Claim("5.17", "QHG-Fuzzy with torque does not reach the desired velocity",
     checks.fuzzy_with_torque_misses_reference, reasons.fuzzy_with_torque_misses_reference),
    Claim("5.19", "QHG-PID has high maximum errors with noise", checks.pid_noisy_errors, reasons.pid_noisy_errors),
    Claim("5.25", "Stimulation rises with the bushing damping", 
     checks.load_raises("stim_mean_Q", "(average Q)"), reasons.load_raises("stim_mean_Q")),
    Claim("5.26", "Maximum errors rise with the bushing damping", 
     checks.load_raises("t1_max_error_deg_s", "deg/s (t1)"), reasons.load_raises("t1_max_error_deg_s")),
    Claim("5.21-5.24", "The mean velocity falls as the load grows",
     checks.load_lowers_velocity, reasons.load_lowers_velocity),
    Claim("5.26", "QHG-PI has no overshoot with any load",
     checks.pi_no_overshoot_with_load, reasons.pi_no_overshoot_with_load),
    Claim("5.22", "At 3 N m/(rad/s) QHG-PI+OSC has the smallest t1 maximum error",
     checks.bushing_3_errors, reasons.bushing_3_errors),
    Claim("5.27, 5.29", "QHG-PI and QHG-PI+OSC (1.90 m) with torque stop working",
     checks.tall_with_torque_breaks, reasons.tall_with_torque_breaks),
    Claim("5.28, 5.30", "QHG-Fuzzy (1.70 m and 1.90 m) with torque does not reach the desired velocity",
     checks.fuzzy_other_heights_miss_reference, reasons.fuzzy_other_heights_miss_reference),
    Claim("5.31-5.33", "Nonzero average activation increases a lot with torque for the scaled models",
     checks.torque_raises_nonzero_activation, reasons.torque_raises_nonzero_activation),
    Claim("5.37, 5.41", "Fatigue roughly halves QH-Manual's maximum error",
     checks.fatigue_halves_manual_error, reasons.fatigue_halves_manual_error),
    Claim("5.39, 5.40", "Average activation barely changes with T_r = 30 s and is slightly greater with T_r = 60 s",
     checks.fatigue_activation, reasons.fatigue_activation),
]


ROWING_CLAIMS: list[Claim] = [
    Claim("6.5", "Maximum seat velocity rises with the constant level (0.26 m/s at 0.25 to 0.88 m/s at 0.75)",
     checks.constant_levels_raise("max_seat_velocity_m_s", "m/s", "0.26 to 0.88"),
     reasons.constant_levels_raise("max_seat_velocity_m_s")),
    Claim("6.5", "Strokes per minute rise with the constant level; 0.75 is the highest (23.86/min)",
     checks.constant_levels_raise("strokes_per_minute", "strokes/min", "0.75: 23.86"),
     reasons.constant_levels_raise("strokes_per_minute")),
    Claim("6.12", "ATT reaches a higher maximum velocity than constant 0.50 and 0.75",
     checks.att_faster_than_constants, reasons.att_faster_than_constants),
    Claim("6.12", "ATT rows fewer strokes per minute than constant 0.50",
     checks.att_fewer_strokes_than_constant_half, reasons.att_fewer_strokes_than_constant_half),
    Claim("6.11", "ATT's nonzero average quadriceps stimulation is below constant 0.50's",
     checks.att_lower_quadriceps_than_constant_half, reasons.att_lower_quadriceps_than_constant_half),
    Claim("6.12", "ATT+AMP's maximum velocity is similar to ATT's",
     checks.amp_velocity_like_att, reasons.amp_velocity_like_att),
    Claim("6.11", "ATT+OSC has the smallest nonzero average quadriceps and hamstrings stimulation",
     checks.osc_lowest_stimulation, reasons.osc_lowest_stimulation),
    Claim("6.12", "ATT+OSC and ATT+OSC+AMP row more strokes per minute than constant 0.50",
     checks.osc_more_strokes_than_constant_half, reasons.osc_more_strokes_than_constant_half),
    Claim("6.16", "ATT and ATT+OSC have the best energy cost efficiency of the attractor controllers",
     checks.att_and_osc_most_efficient, reasons.att_and_osc_most_efficient),
]


# The equipment `fessim reproduce cycling` uses unless told: the lab's, under which 11 of the 24
# cycling claims hold against 8 on fessim's own (README, "Equipment").
REPRODUCE_EQUIPMENT = "lab-2016"
# What `fessim reproduce EXERCISE` runs: the study matrix (fessim.thesis.studies) and its claims.
THESIS_STUDIES = {"cycling": ("cycling_thesis.toml", CLAIMS), "rowing": ("rowing_thesis.toml", ROWING_CLAIMS)}


def check_claims(table: pd.DataFrame, claims: list[Claim] = CLAIMS, study_dir: Path | None = None) -> list[ClaimResult]:
    """Every claim of a claim list (the cycling one by default) evaluated on a study summary; a
    claim that fails carries its measured reason, which may read the runs' traces in study_dir."""
    return [claim.evaluate(table, study_dir) for claim in claims]


def _verdict(holds: bool | None, unknown: str = "?") -> str:
    return unknown if holds is None else ("yes" if holds else "no")


def claims_markdown(results: list[ClaimResult]) -> str:
    """The claim-by-claim table as Markdown (for notes and terminals)."""
    return claims_side_by_side_markdown({"measured here": results})


def claims_side_by_side_markdown(columns: dict[str, list[ClaimResult]]) -> str:
    """The claims of several studies (e.g. one per equipment) side by side, with the count that holds."""
    head = "| figures | claim | " + " | ".join(f"{name} | holds | explanation" for name in columns) + " |"
    lines = [head, "|---" * (2 + 3 * len(columns)) + "|"]
    first = next(iter(columns.values()))
    for i, result in enumerate(first):
        cells = " | ".join(f"{r.measured} | {_verdict(r.holds)} | {r.explanation}"
                           for r in (results[i] for results in columns.values()))
        lines.append(f"| {result.claim.figures} | {result.claim.text} | {cells} |")
    totals = [f" | **{sum(r.holds is True for r in results)} of {len(results)}** | " for results in columns.values()]
    lines.append("| | **claims that hold** |" + "|".join(totals) + "|")
    return "\n".join(lines)


def claims_table_html(columns: dict[str, list[ClaimResult]]) -> str:
    """The claims as an HTML table: per column (e.g. per equipment) what was measured, whether the
    claim holds, and why not."""
    first = next(iter(columns.values()))
    heads = "".join(f"<th>{html.escape(name)}</th><th>holds</th><th>explanation</th>" for name in columns)
    rows = []
    for i, result in enumerate(first):
        cells = "".join(
            f"<td>{html.escape(c.measured)}</td><td class='{_verdict(c.holds, 'unknown')}'>"
            f"{_verdict(c.holds, 'unknown')}</td><td>{html.escape(c.explanation)}</td>"
            for c in (results[i] for results in columns.values()))
        rows.append(f"<tr><td>{html.escape(result.claim.figures)}</td><td>{html.escape(result.claim.text)}</td>"
                    f"{cells}</tr>")
    counts = ", ".join(f"{name}: {sum(c.holds is True for c in results)} of {len(results)} hold"
                       for name, results in columns.items())
    return (f"<h2>The thesis's claims, measured here</h2><p>{html.escape(counts)}</p><table><tr><th>figures</th>"
            f"<th>claim</th>{heads}</tr>{''.join(rows)}</table>")


def write_claims_page(folder: Path, columns: dict[str, list[ClaimResult]], title: str) -> Path:
    """claims.html: the claims of several studies side by side (one column group per study)."""
    page = Path(folder) / "claims.html"
    page.write_text(f"""<!doctype html><html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;margin:1em}}table{{border-collapse:collapse}}
td,th{{border:1px solid #ccc;padding:4px 8px;vertical-align:top}}
.yes{{background:#d8f5d0}}.no{{background:#f8d4d0}}.unknown{{background:#eee}}</style></head>
<body><h1>{html.escape(title)}</h1>{claims_table_html(columns)}</body></html>
""")
    return page
