"""The stimulator channel's mapping and device limits, and the stimulator's own clock."""

from __future__ import annotations

import math

import pytest

from fessim.stimulation import DEFAULT_CHANNEL_BY_MODEL, MODELS, Channel, StimulationError, Stimulator, check_pulse


def test_u_maps_threshold_to_saturation_and_holds_the_other_parameter_at_its_max():
    channel = Channel(modulated="pulse_width", frequency_hz=33.0, current_range_ma=(50.0, 80.0),
                      pulse_width_range_us=(100.0, 450.0), threshold=150.0, saturation=450.0)
    assert channel.parameters(0.0) is None
    assert channel.parameters(-0.3) is None
    assert channel.parameters(0.5) == (300.0, 80.0, 33.0)
    assert channel.parameters(1.0) == (450.0, 80.0, 33.0)
    assert channel.parameters(1.7) == (450.0, 80.0, 33.0)
    assert channel.parameters(1e-9)[0] == pytest.approx(150.0)
    current = Channel(modulated="current", current_range_ma=(0.0, 110.0), pulse_width_range_us=(500.0, 500.0),
                      frequency_hz=50.0, threshold=10.0, saturation=110.0)
    assert current.parameters(0.25) == (500.0, 35.0, 50.0)


@pytest.mark.parametrize("fields, message", [
    (dict(current_range_ma=(0.0, 140.0)), "current_range_ma: 140 mA is outside the device's 0-130 mA"),
    (dict(pulse_width_range_us=(10.0, 500.0)), "pulse_width_range_us: 10 µs is outside the device's 20-500 µs"),
    (dict(frequency_hz=60.0), "frequency_hz: 60 Hz is outside the device's 1-50 Hz"),
    (dict(pulse_width_range_us=(400.0, 300.0), threshold=300.0, saturation=400.0),
     "pulse_width_range_us: min 400 µs is above max 300 µs"),
    (dict(threshold=500.0, saturation=500.0), "threshold: 500 µs is not below the saturation 500 µs"),
    (dict(pulse_width_range_us=(200.0, 500.0), threshold=150.0), "threshold: 150 µs is outside the pulse_width "
                                                                 "range 200-500 µs"),
    (dict(modulated="current", threshold=20.0, saturation=110.0, current_range_ma=(0.0, 100.0)),
     "saturation: 110 mA is outside the current range 0-100 mA"),
    (dict(modulated="amplitude"), "modulated: 'amplitude' is not one of pulse_width, current, frequency"),
])
def test_bad_channel_fields_raise_one_line_naming_the_field(fields, message):
    with pytest.raises(StimulationError) as error:
        Channel(**fields)
    assert str(error.value) == message
    assert "\n" not in str(error.value)
    assert error.value.field == message.split(":")[0]


def test_check_pulse_names_the_argument():
    with pytest.raises(StimulationError, match=r"^current_ma: 200 mA is outside the device's 0-130 mA$"):
        check_pulse(33.0, 300.0, 200.0)
    check_pulse(1.0, 20.0, 0.0)
    check_pulse(50.0, 500.0, 130.0)


def test_every_model_has_a_default_channel():
    assert set(DEFAULT_CHANNEL_BY_MODEL) == set(MODELS)


def _collect(stimulator, group, period_s, periods, u=0.5):
    pulses = []
    for n in range(periods):
        stimulator.command(n * period_s, {group: u})
        pulses += stimulator.pulses(n * period_s, (n + 1) * period_s)[group]
    return pulses


def test_pulses_fire_on_the_stimulator_clock_not_the_control_clock():
    stimulator = Stimulator({"RQ": Channel(frequency_hz=33.0)})
    pulses = _collect(stimulator, "RQ", 0.02, 50)
    assert [t for t, _, _ in pulses] == [k / 33.0 for k in range(33)]
    assert {(w, i) for _, w, i in pulses} == {(325.0, 100.0)}


@pytest.mark.parametrize("frequency_hz, period_s", [(50.0, 0.02), (50.0, 0.005), (40.0, 0.001), (33.0, 0.005)])
def test_every_pulse_fires_once_across_contiguous_intervals(frequency_hz, period_s):
    """Interval bounds computed as n * period, pulse times as k / f: a pulse at an interval's end belongs to
    the next interval, none is lost or doubled by rounding."""
    stimulator = Stimulator({"Q": Channel(frequency_hz=frequency_hz)})
    periods = round(2.0 / period_s)
    times = [t for t, _, _ in _collect(stimulator, "Q", period_s, periods)]
    assert times == [k / frequency_hz for k in range(round(2.0 * frequency_hz))]
    stimulator = Stimulator({"Q": Channel(frequency_hz=50.0)})
    stimulator.command(0.0, {"Q": 1.0})
    assert [t for t, _, _ in stimulator.pulses(0.0, 0.02)["Q"]] == [0.0]
    assert [t for t, _, _ in stimulator.pulses(0.02, 0.04)["Q"]] == [0.02]


def test_each_pulse_carries_the_latest_parameters_and_u_0_fires_nothing():
    stimulator = Stimulator({"RQ": Channel(frequency_hz=25.0), "LQ": Channel(frequency_hz=25.0)})
    stimulator.command(0.0, {"RQ": 1.0, "LQ": 0.0})
    first = stimulator.pulses(0.0, 0.1)
    assert [p[1] for p in first["RQ"]] == [500.0] * 3
    assert first["LQ"] == []
    assert stimulator.sent("LQ") == (0.0, 0.0, 0.0)
    assert stimulator.sent("RQ") == (500.0, 100.0, 25.0)
    stimulator.command(0.1, {"RQ": 0.5})
    assert [p[:2] for p in stimulator.pulses(0.1, 0.2)["RQ"]] == [(0.12, 325.0), (0.16, 325.0)]
    stimulator.command(0.2, {"RQ": 0.0})
    assert stimulator.pulses(0.2, 0.4)["RQ"] == []
    stimulator.command(0.4, {"RQ": 0.5})  # back on: the next tick of its own clock, 0.4 s
    assert [p[0] for p in stimulator.pulses(0.41, 0.5)["RQ"]] == [0.44, 0.48]
    with pytest.raises(ValueError, match="'RH' has no channel"):
        stimulator.command(0.5, {"RH": 0.5})


def test_frequency_modulated_train_starts_at_the_command_and_retimes_from_the_last_pulse():
    channel = Channel(modulated="frequency", frequency_hz=50.0, threshold=10.0, saturation=50.0,
                      pulse_width_range_us=(300.0, 300.0))
    stimulator = Stimulator({"Q": channel})
    stimulator.command(0.013, {"Q": 0.25})  # 20 Hz
    assert [p[0] for p in stimulator.pulses(0.0, 0.07)["Q"]] == pytest.approx([0.013, 0.063])
    stimulator.command(0.07, {"Q": 1.0})  # 50 Hz: 20 ms after the last pulse, at 0.083 s
    assert [p[0] for p in stimulator.pulses(0.07, 0.12)["Q"]] == pytest.approx([0.083, 0.103])
    assert stimulator.sent("Q") == (300.0, 100.0, 50.0)
    stimulator.command(0.12, {"Q": 0.25})  # 20 Hz: 50 ms after 0.103 s
    assert [p[0] for p in stimulator.pulses(0.12, 0.2)["Q"]] == pytest.approx([0.153])
    stimulator.command(0.2, {"Q": 1.0})  # 50 Hz, 20 ms after 0.153 s has passed: at once
    assert [p[0] for p in stimulator.pulses(0.2, 0.25)["Q"]] == pytest.approx([0.2, 0.22, 0.24])
    stimulator.command(0.25, {"Q": 0.0})
    assert stimulator.pulses(0.25, 0.4)["Q"] == []


def test_a_repeated_command_keeps_the_latched_parameters_and_a_latch_in_between_is_not_lost():
    channel = Channel(modulated="frequency", frequency_hz=50.0, threshold=10.0, saturation=50.0,
                      pulse_width_range_us=(300.0, 300.0))
    stimulator = Stimulator({"Q": channel})
    stimulator.command(0.013, {"Q": 0.25})  # 20 Hz from 0.013 s
    stimulator.command(0.05, {"Q": 0.25})  # the same u: the train keeps its clock (not restarted at 0.05 s)
    assert [p[0] for p in stimulator.pulses(0.0, 0.1)["Q"]] == pytest.approx([0.013, 0.063])
    stimulator.latch(0.1, "Q", None)  # a replayed session switches it off
    stimulator.command(0.12, {"Q": 0.25})  # the same u as the last command: on again, from 0.12 s
    assert stimulator.sent("Q") == (300.0, 100.0, 20.0)
    assert [p[0] for p in stimulator.pulses(0.1, 0.2)["Q"]] == pytest.approx([0.12, 0.17])
    with pytest.raises(StimulationError, match="NaN"):
        stimulator.command(0.2, {"Q": math.nan})
