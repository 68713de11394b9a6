"""The SCI rider's Ding fatigue-rate factor (machines.RIDERS["sci"]), from Bickel et al. 2004.

Bickel, Slade, VanHiel, Warren & Dudley 2004 (J Rehabil Res Dev 41(1):33-40) stimulated the quadriceps
with trains of six 200 us pulses 70 ms apart at a 50 % duty cycle (one train every 0.70 s); after 180
trains the peak torque had fallen 44 % in able-bodied people and 67 % in chronic SCI. This runs fessim's
ding2007 through that protocol with its three fatigue rates (alpha_A, alpha_tau1, alpha_Km) times k and
finds the k of each drop. Their ratio is the factor by which a paralysed quadriceps fatigues faster than
the able-bodied one Ding et al. 2003 fitted.

    python bench/sci_fatigue_rates.py
    # measured: k = 1 (Ding 2003's rates) drop -20 % (the peak grows); k_ab 5.01, k_sci 8.31, ratio 1.66
"""

from scipy.optimize import brentq

from fessim.stimulation.ding import DING2003_FATIGUE, FATIGUE_RATES
from fessim.stimulation.registry import make_model

TRAIN_PERIOD_S = 0.70
PULSES, PULSE_SPACING_S, PULSE_WIDTH_US, CURRENT_MA = 6, 0.070, 200.0, 100.0
TRAINS = 180
STEP_S = 0.005


def peak_force_drop(k: float) -> float:
    """1 - the last train's peak force / the first's, with the fatigue rates times k."""
    model = make_model("ding2007", None, **{name: k * DING2003_FATIGUE[name] for name in FATIGUE_RATES})
    peaks, t_s = [], 0.0
    for train in range(TRAINS):
        start_s, peak_n = train * TRAIN_PERIOD_S, 0.0
        pulses = [start_s + i * PULSE_SPACING_S for i in range(PULSES)]
        while t_s < start_s + TRAIN_PERIOD_S - 1e-9:
            end_s = min(t_s + STEP_S, start_s + TRAIN_PERIOD_S)
            model.advance(end_s, [(p, PULSE_WIDTH_US, CURRENT_MA) for p in pulses if t_s <= p < end_s], 0.0)
            t_s = end_s
            peak_n = max(peak_n, model.force_n)
        peaks.append(peak_n)
    return 1.0 - peaks[-1] / peaks[0]


if __name__ == "__main__":
    print(f"Ding 2003's rates (k = 1): drop {100 * peak_force_drop(1.0):.1f} %")
    k_able = brentq(lambda k: peak_force_drop(k) - 0.44, 0.05, 20.0)
    k_sci = brentq(lambda k: peak_force_drop(k) - 0.67, 0.05, 50.0)
    print(f"k for 44 % (able-bodied): {k_able:.2f}; for 67 % (chronic SCI): {k_sci:.2f}; ratio {k_sci / k_able:.2f}")
