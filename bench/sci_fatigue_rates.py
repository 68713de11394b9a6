"""Ding 2007 (fessim) under Bickel et al. 2004's fatigue protocol: 6 pulses of 200 us, 70 ms apart, 50 % duty
(one train every 0.70 s), 180 trains; peak force drop for a scale k of the three fatigue rates."""
import sys
from fessim.stimulation.registry import make_model
from fessim.stimulation.ding import DING2003_FATIGUE
from scipy.optimize import brentq
PERIOD_S = 0.70
def drop(k):
    m = make_model("ding2007", None, alpha_a_per_s2=k*DING2003_FATIGUE["alpha_a_per_s2"],
                   alpha_tau1_per_n=k*DING2003_FATIGUE["alpha_tau1_per_n"], alpha_km_per_s_n=k*DING2003_FATIGUE["alpha_km_per_s_n"])
    peaks=[]; t=0.0; h=0.005
    for c in range(180):
        t0=c*PERIOD_S; peak=0.0
        pulses=[t0+i*0.070 for i in range(6)]
        while t < t0+PERIOD_S-1e-9:
            te=min(t+h, t0+PERIOD_S)
            m.advance(te, [(p,200.0,100.0) for p in pulses if t<=p<te], 0.0); t=te
            peak=max(peak,m.force_n)
        peaks.append(peak)
    return 1-peaks[-1]/peaks[0]
print("k=1 drop", drop(1.0))
kab=brentq(lambda k: drop(k)-0.44, 0.05, 20); ksci=brentq(lambda k: drop(k)-0.67, 0.05, 50)
print("k_ab", kab, "k_sci", ksci, "ratio", ksci/kab)
