"""A Ding model's states and parameters as rows of numbers, the layout fessim.stimulation.ding and its compiled
kernel (fessim.stimulation.ding_kernel) share."""

STATE_FIELDS = ("t_s", "cn", "calcium_sum", "f_n", "a_n_per_s", "tau1_s", "km", "force_gain", "last_pulse_s")
T, CN, S, F, A, TAU1, KM, GAIN, LAST = range(len(STATE_FIELDS))  # last_pulse_s is NaN before the first pulse
PARAMETER_FIELDS = ("tau_c_s", "a_rest_n_per_s", "tau1_rest_s", "tau2_s", "km_rest", "r0_km_offset",
                    "alpha_a_per_s2", "alpha_tau1_per_n", "alpha_km_per_s_n", "tau_fat_s",
                    "fatigue", "max_step_s", "reference_force_n")
(TAU_C, A_REST, TAU1_REST, TAU2, KM_REST, R0_OFFSET, ALPHA_A, ALPHA_TAU1, ALPHA_KM, TAU_FAT,
 FATIGUE, MAX_STEP, REFERENCE) = range(len(PARAMETER_FIELDS))
