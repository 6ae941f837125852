"""Numbers printed in [001] chapter 4 (UYS-1 thesis), transcribed by hand: data, not computed.

Decimal commas of the thesis are written with points. Oscillation bands are the +- half-widths printed.
"""

from __future__ import annotations

# Table 4.1: 90 deg pitch error, no initial rate, kp = 1; settling into +-1 deg (pitch, yaw), +-3 deg (roll).
T41_SETTLING_S = {1: 167.13, 2: 69.29, 3: 46.12, 4: 37.16, 5: 24.17, 6: 31.95, 7: 35.80, 8: 40.44, 9: 42.05,
                  10: 46.03}
# Text after Table 4.1: steady oscillations (pitch/yaw, roll) for kd < 4, kd = 4, kd = 5.
T41_BANDS_DEG = {"kd<4": (0.04, 0.3), 4: (0.05, 0.35), 5: (0.2, 0.8)}

# Table 4.2: zero attitude error, 2 deg/s pitch rate; settling into +-0.35 deg; unstable for kd >= 7.
T42_SETTLING_S = {1: 7.82, 2: 6.45, 3: 8.68, 4: 10.50, 5: 11.49, 6: 349.76}
T42_UNSTABLE_FROM_KD = 7
T42_BANDS_DEG = {"kd<4": (0.03, 0.3), 4: (0.04, 0.4), 5: (0.2, 0.8)}

# Table 4.3: 90 deg pitch error + 2 deg/s pitch rate; settling into +-0.38 deg.
# kd: (settling s, pitch/yaw band deg, roll band deg)
T43 = {2: (61.15, 0.025, 0.27), 3: (48.32, 0.030, 0.31), 4: (45.50, 0.060, 0.43), 5: (37.41, 0.190, 0.70),
       6: (40.65, 0.380, 1.00)}
T43_KD27 = (2.7, 59.66, 0.028)  # text: "up to about kd = 2.7 (+-0.028 deg), settling 59.66 s"

# Table 4.4: 45 deg on every angle + 2 deg/s on every axis.
T44 = {2.5: (33.75, 0.024, 0.27), 3.0: (35.63, 0.024, 0.33), 3.5: (31.64, 0.036, 0.25), 4.0: (29.93, 0.053, 0.36)}

# Fifth simulation (no table): kd = 2.5 kp, kp from 0.5 to 3: "for kp >= 1.5 the steady-state error starts
# to increase".
S415_KP_GROWTH_FROM = 1.5

# Table 4.5: 180 deg pitch error + 2 deg/s pitch rate, kp = 1, kd = 2.5 (raw star-tracker measurements).
T45 = (90.70, 0.025, 0.37)

# [001 4.2] EKF vs raw sensor: "controls the attitude in less than 40 s" (Fig 4.1), both keep +-0.5 deg in
# steady state (Fig 4.2, t in [200, 1000] s), the EKF attenuates the noisy steady-state attitude response and
# does not reduce the rate error (rate is the filter's input).
S42_SETTLING_UPPER_S = 40.0
S42_BAND_UPPER_DEG = 0.5

# [001 4.3] second (perturbed) simulation: mean steady-state and maximum power of the three wheels [W].
S43_MEAN_POWER_W = {"pd_empirical": 0.47, "robust_pd": 0.43, "robust_pid": 0.39}
S43_MAX_POWER_W = {"pd_empirical": 0.836, "robust_pd": 0.738, "robust_pid": 0.678}

# [001 4.4] underactuated: settling "about 80 s" (CNBQ) vs "about 105 s" (Horri-Palmer), first (noise-free)
# and second (noisy, EKF, orbital disturbance) simulations; "an improvement of about 24 %"; the hybrid of
# the third simulation settles "practically the same" as the CNBQ.
S44_SETTLING_S = {"horri_palmer": 105.0, "cnbq": 80.0}
S44_IMPROVEMENT = 0.24

# Table 4.6: simulated-annealing settings.
T46 = {"lambda0": (4.0, 40.0, 0.4, 3.0, 1.0), "T0_factor": 1.0 / 3.0, "T_MAX_s": 300.0, "T_MIN_s": 100.0,
       "iterations": 120, "decay": 10.0}
