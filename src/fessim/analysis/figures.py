"""Figures a person would rather look at than read: the run laid out like Figure 5.7."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from fessim.analysis.metrics import crank_power_w
from fessim.controllers.groups import KINDS, SIDES, MuscleGroup

GROUP_NAMES = {"Q": "quadriceps", "H": "hamstrings", "G": "gluteus"}
SIDE_COLOURS = {"R": "tab:blue", "L": "tab:red"}
# zlib's fastest level for figures drawn for every run and report: a run figure 12-20 % faster, its file about 20 %
# larger (210 -> 250 kB)
QUICK_PNG = {"compress_level": 1}


def wrapped_degrees(angle_rad: pd.Series) -> np.ndarray:
    """An angle in degrees with NaN at the sample after each 360-degree wrap, so no line is drawn
    across it."""
    degrees = np.degrees(angle_rad.to_numpy(dtype=float))
    jumps = np.abs(np.diff(degrees, prepend=degrees[:1])) > 180.0
    return np.where(jumps, np.nan, degrees)


def capacity_groups(trace: pd.DataFrame) -> list[str]:
    """Groups whose FES force capacity the trace holds (none under the excitation model)."""
    return [c.removeprefix("force_capacity_") for c in trace.columns if c.startswith("force_capacity_")]


def plot_force_capacity(axis, trace: pd.DataFrame) -> None:
    """Each group's force capacity (1 rested; A / A_rest for the Ding models) against time."""
    for group in capacity_groups(trace):
        axis.plot(trace["time_s"], trace[f"force_capacity_{group}"], lw=0.8, label=group)
    axis.set_ylabel("force capacity\n(1 = rested)")
    axis.legend(loc="lower left", fontsize="small", ncols=3)


# Above this simulated time the cycling figure shows the session (window means) instead of each cycle.
SESSION_FIGURE_AFTER_S = 120.0
SESSION_WINDOW_S = 5.0


def plot_cycling_session(trace: pd.DataFrame, path: Path, title: str = "") -> None:
    """A long run at a glance: cadence (5 s means, with the window's range) against the reference,
    the crank power (5 s means) when the machine has a load, each group's mean stimulation, and under an FES model the pulse width or current sent while
    firing and each group's force capacity."""
    period_s = float(trace["time_s"].iloc[1] - trace["time_s"].iloc[0])
    samples = max(1, round(SESSION_WINDOW_S / period_s))
    every = max(1, samples // 10)  # a point every half window is enough to draw

    def windowed(column: pd.Series, how: str = "mean") -> np.ndarray:
        return getattr(column.rolling(samples, min_periods=1), how)().to_numpy()[::every]

    time_s = trace["time_s"].to_numpy()[::every]
    fes = capacity_groups(trace)
    power = "load_torque_n_m" in trace and bool((trace["load_torque_n_m"] != 0).any())
    panels = 2 + int(power) + (2 if fes else 0)
    figure = Figure(figsize=(9, 2.3 * panels))
    axes = list(figure.subplots(panels, 1, sharex=True))
    velocity_deg_s = trace["crank_velocity_rad_s"] * 180 / math.pi
    axes[0].fill_between(time_s, windowed(velocity_deg_s, "min"), windowed(velocity_deg_s, "max"),
                         color="tab:blue", alpha=0.2, lw=0, label="range in the window")
    axes[0].plot(time_s, windowed(velocity_deg_s), color="tab:blue", lw=1.0, label=f"crank, {SESSION_WINDOW_S:g} s mean")
    axes[0].plot(time_s, trace["reference_velocity_rad_s"].to_numpy()[::every] * 180 / math.pi, color="tab:red",
                 lw=0.8, label="reference")
    axes[0].set_ylabel("crank velocity (deg/s)")
    axes[0].secondary_yaxis("right", functions=(lambda deg_s: deg_s / 6.0, lambda rpm: rpm * 6.0)).set_ylabel("rpm")
    axes[0].legend(loc="lower right", fontsize="small")
    if power:
        power_axis = axes.pop(1)
        power_w = pd.Series(crank_power_w(trace))
        power_axis.plot(time_s, windowed(power_w), color="tab:green", lw=1.0)
        power_axis.set_ylabel(f"crank power (W)\n({SESSION_WINDOW_S:g} s mean)")
    for group in [c.removeprefix("stim_") for c in trace.columns if c.startswith("stim_")]:
        axes[1].plot(time_s, windowed(trace[f"stim_{group}"]), lw=0.8, label=group)
    axes[1].set_ylabel(f"stimulation u\n({SESSION_WINDOW_S:g} s mean)")
    axes[1].legend(loc="upper right", fontsize="small", ncols=3)
    if fes:
        fired = trace[[f"frequency_hz_{g}" for g in fes]].to_numpy() > 0
        currents = trace[[f"current_ma_{g}" for g in fes]].to_numpy()[fired]
        modulated = "current_ma" if currents.size and currents.std() > 0 else "pulse_width_us"
        for group in fes:
            sent = trace[f"{modulated}_{group}"].where(trace[f"frequency_hz_{group}"] > 0)
            axes[2].plot(time_s, sent.rolling(samples, min_periods=1).mean().to_numpy()[::every], lw=0.8, label=group)
        axes[2].set_ylabel({"pulse_width_us": "pulse width (us)", "current_ma": "current (mA)"}[modulated]
                           + "\nwhile firing")
        plot_force_capacity(axes[3], trace.iloc[::every])
    axes[-1].set_xlabel("time (s)")
    if title:
        axes[0].set_title(title)
    figure.tight_layout()
    figure.savefig(path, dpi=120, pil_kwargs=QUICK_PNG)


def _stacked_layout(figure: Figure, left_in: float = 1.05, right_in: float = 0.15, top_in: float = 0.35,
                    bottom_in: float = 0.5) -> None:
    """Margins for panels stacked on a shared time axis (inches: two-line y labels on the left, the
    title on top, the time axis below)."""
    width_in, height_in = figure.get_size_inches()
    figure.subplots_adjust(left=left_in / width_in, right=1 - right_in / width_in, top=1 - top_in / height_in,
                           bottom=bottom_in / height_in, hspace=0.12)


def plot_cycling_run(trace: pd.DataFrame, path: Path, title: str = "") -> None:
    """Stimulation per group and leg, crank angle with the ideal angle, velocity with the reference;
    under an FES model, each group's force capacity too. A run longer than SESSION_FIGURE_AFTER_S
    is drawn as a session (plot_cycling_session)."""
    if trace["time_s"].iloc[-1] > SESSION_FIGURE_AFTER_S:
        plot_cycling_session(trace, path, title)
        return
    kinds = [k for k in KINDS if any(f"stim_{MuscleGroup(s, k)}" in trace.columns for s in SIDES)]
    fes = bool(capacity_groups(trace))
    panels = len(kinds) + 2 + (1 if fes else 0)
    figure = Figure(figsize=(9, 2.0 * panels))
    axes = figure.subplots(panels, 1, sharex=True)
    axes[-1].set_xlabel("time (s)")
    if fes:
        plot_force_capacity(axes[-1], trace)
        axes = axes[:-1]
    time_s = trace["time_s"]
    for axis, kind in zip(axes, kinds):
        for side, colour in SIDE_COLOURS.items():
            column = f"stim_{MuscleGroup(side, kind)}"
            if column in trace:
                axis.plot(time_s, trace[column], color=colour, lw=0.8,
                          label="right leg" if side == "R" else "left leg")
        axis.set_ylabel(f"{GROUP_NAMES[kind]}\nstimulation (0-1)")
        axis.set_ylim(-0.05, 1.05)
    axes[0].legend(loc="upper right", fontsize="small")
    angle_axis, velocity_axis = axes[-2], axes[-1]
    angle_axis.plot(time_s, wrapped_degrees(trace["crank_angle_rad"]), color="tab:blue", lw=0.6,
                    label="crank")
    angle_axis.plot(time_s, wrapped_degrees(trace["ideal_crank_angle_rad"]), color="tab:red",
                    lw=0.6, label="ideal (at the reference velocity)")
    if "oscillator_angle_rad" in trace:
        angle_axis.plot(time_s, wrapped_degrees(trace["oscillator_angle_rad"]), color="tab:green",
                        lw=0.6, label="controller oscillator c1")
    angle_axis.set_ylabel("crank angle (deg)")
    angle_axis.legend(loc="upper right", fontsize="small")
    velocity_axis.plot(time_s, trace["crank_velocity_rad_s"] * 180 / math.pi, color="tab:blue",
                       lw=0.8, label="crank")
    velocity_axis.plot(time_s, trace["reference_velocity_rad_s"] * 180 / math.pi,
                       color="tab:red", lw=0.8, label="reference")
    if "oscillator_velocity_rad_s" in trace:
        velocity_axis.plot(time_s, trace["oscillator_velocity_rad_s"] * 180 / math.pi,
                           color="tab:green", lw=0.8, label="coupled oscillators output")
    velocity_axis.set_ylabel("crank velocity (deg/s)")
    velocity_axis.legend(loc="lower right", fontsize="small")
    if title:
        axes[0].set_title(title)
    _stacked_layout(figure)  # tight_layout's search costs about a third of the figure
    figure.savefig(path, dpi=120, pil_kwargs=QUICK_PNG)


def plot_energetics(traces: dict[str, pd.DataFrame], path: Path, window_s: float = 1.0) -> bool:
    """Metabolic rate, positive work rate and efficiency over time, one line per run (Fig 5.44).

    Rates are W/kg of the driven muscles; efficiency (eq 4.5) is taken over a moving window of
    window_s seconds. False when no trace holds energetics.
    """
    traces = {label: t for label, t in traces.items() if "metabolic_total_w" in t and len(t)}
    if not traces:
        return False
    figure = Figure(figsize=(9, 7.5))
    axes = figure.subplots(3, 1, sharex=True)
    for label, trace in traces.items():
        samples = max(1, round(window_s / float(trace["time_s"].diff().median())))
        metabolic = trace["metabolic_total_w"].rolling(samples, min_periods=samples).mean()
        work = trace["work_rate_positive_w"].rolling(samples, min_periods=samples).mean()
        axes[0].plot(trace["time_s"], trace["metabolic_total_w_kg"], lw=0.7, label=label)
        axes[1].plot(trace["time_s"], trace["work_rate_total_w_kg"], lw=0.7, label=label)
        axes[2].plot(trace["time_s"], 100 * work / metabolic, lw=0.9, label=label)
    axes[0].set_ylabel("metabolic rate\n(W/kg muscle)")
    axes[1].set_ylabel("positive work rate\n(W/kg muscle)")
    axes[2].set_ylabel(f"efficiency (%)\n{window_s:g} s window")
    axes[2].set_xlabel("time (s)")
    axes[0].legend(fontsize="small", ncols=min(len(traces), 4))
    _stacked_layout(figure, top_in=0.15)  # no title
    figure.savefig(path, dpi=110, pil_kwargs=QUICK_PNG)
    return True


def plot_rowing_run(trace: pd.DataFrame, path: Path, title: str = "") -> None:
    """Laid out like Figure 6.3: (a) stimulation, motion angle with the oscillator, seat position
    and velocity; (b) handle force, position and velocity; under an FES model, a row below with
    each group's force capacity."""
    fes = bool(capacity_groups(trace))
    figure = Figure(figsize=(13, 12 if fes else 10))
    axes = figure.subplots(6 if fes else 5, 2, sharex=True)
    if fes:
        plot_force_capacity(axes[5, 0], trace)
        for group in capacity_groups(trace):
            axes[5, 1].plot(trace["time_s"], trace[f"fes_force_{group}"], lw=0.8, label=group)
        axes[5, 1].set_ylabel("FES force\n(normalised)")
        axes[5, 1].legend(loc="upper right", fontsize="small")
        axes = axes[:5]
    time_s = trace["time_s"]
    seat_axes, handle_axes = axes[:, 0], axes[:, 1]
    for axis, group, name in ((seat_axes[0], "Q", "quadriceps"), (seat_axes[1], "H", "hamstrings")):
        axis.plot(time_s, trace[f"stim_{group}"], lw=0.8, color="tab:blue")
        axis.set_ylabel(f"{name}\nstimulation (0-1)")
        axis.set_ylim(-0.05, 1.05)
    seat_axes[2].plot(time_s, wrapped_degrees(trace["motion_angle_rad"]), lw=0.8, label="motion angle")
    if "oscillator_angle_rad" in trace:
        seat_axes[2].plot(time_s, wrapped_degrees(trace["oscillator_angle_rad"]), lw=0.8, color="tab:green",
                          label="controller oscillator")
    seat_axes[2].set_ylabel("angle (deg)")
    seat_axes[2].legend(fontsize="small", loc="upper right")
    seat_axes[3].plot(time_s, trace["seat_position_m"], lw=0.8)
    seat_axes[3].set_ylabel("seat position (m)")
    seat_axes[4].plot(time_s, trace["seat_velocity_m_s"], lw=0.8)
    seat_axes[4].set_ylabel("seat velocity (m/s)")
    seat_axes[4].set_xlabel("time (s)")
    for column, label in (("arm_pull_force_n", "voluntary arm pull"), ("chain_force_n", "chain")):
        if column in trace:
            handle_axes[0].plot(time_s, trace[column], lw=0.8, label=label)
    handle_axes[0].set_ylabel("handle force (N)")
    handle_axes[0].legend(fontsize="small", loc="upper right")
    state_codes = {"catch": 0, "drive": 1, "handle_pull": 2, "recovery": 3}
    handle_axes[1].step(time_s, trace["fsc_state"].map(state_codes), where="post", lw=0.8)
    handle_axes[1].set_yticks(list(state_codes.values()), list(state_codes))
    handle_axes[1].set_ylabel("FSC state")
    handle_axes[2].plot(time_s, trace["handle_position_m"], lw=0.8)
    handle_axes[2].set_ylabel("handle position (m)")
    handle_axes[3].plot(time_s, trace["handle_velocity_m_s"], lw=0.8)
    handle_axes[3].set_ylabel("handle velocity (m/s)")
    knees = [c for c in trace.columns if c.startswith("knee_limit_moment_")]
    for column in knees:
        side = {"r": "right knee", "l": "left knee"}[column.removeprefix("knee_limit_moment_").removesuffix("_n_m")]
        handle_axes[4].plot(time_s, trace[column], lw=0.8, label=side)
    handle_axes[4].set_ylabel("knee limit\nmoment (N m)")
    handle_axes[4].set_xlabel("time (s)")
    if knees:
        handle_axes[4].legend(fontsize="small", loc="upper right")
    axes[0, 0].set_title(f"(a) seat {title}")
    axes[0, 1].set_title("(b) handle")
    figure.tight_layout()
    figure.savefig(path, dpi=110, pil_kwargs=QUICK_PNG)


def plot_calibration(time_s, recorded_rpm, simulated_rpm, recorded_w, simulated_w, path: Path) -> None:
    """A calibrated ride: recorded against simulated cadence (rpm), and power (W) when recorded."""
    panels = 1 if recorded_w is None else 2
    figure = Figure(figsize=(9, 2.6 * panels))
    axes = np.atleast_1d(figure.subplots(panels, 1, sharex=True))
    axes[0].plot(time_s, recorded_rpm, color="0.5", lw=0.6, label="recorded")
    axes[0].plot(time_s, simulated_rpm, color="tab:blue", lw=1.0, label="simulated, fitted")
    axes[0].set_ylabel("cadence (rpm)")
    axes[0].legend(loc="lower right", fontsize="small")
    if recorded_w is not None:
        axes[1].plot(time_s, recorded_w, color="0.5", lw=0.6)
        axes[1].plot(time_s, simulated_w, color="tab:green", lw=1.0)
        axes[1].set_ylabel("crank power (W)")
    axes[-1].set_xlabel("time (s)")
    figure.tight_layout()
    figure.savefig(path, dpi=120)
