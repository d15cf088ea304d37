"""The numbers the thesis prints, in one place, under names that say what they are.

A. Sayyad, *Dynamics and Control of a Single Legged Offset Mass Hopping System*.  Each
name carries, in its comment, the table, equation or section that prints it.  Two kinds:

* design data: weights, poles and bounds the thesis chooses (the controllers are built
  from these);
* printed results: fixed points, eigenvalues, linear models, gains and basins (the tests,
  the benchmarks and the basin tables compare against these).

Nothing here is computed by this package; every value is copied from the thesis's text.
"""
from __future__ import annotations

import numpy as np

# --- the nominal gait ----------------------------------------------------------------------
NOMINAL_DS = 0.05                                   # m, Delta s of (2.20) and chapters 3-5

# Table 2.3: Delta s (m) -> fixed point [theta (rad), ldot (m/s), thetadot (rad/s)]
FIXED_POINTS = {
    0.01: (1.41944, 0.61390, 0.05168), 0.02: (1.41488, 1.19596, 0.07931),
    0.03: (1.40994, 1.77437, 0.10261), 0.04: (1.40472, 2.34894, 0.12440),
    0.05: (1.39924, 2.91937, 0.14544), 0.06: (1.39350, 3.48536, 0.16603),
    0.07: (1.38751, 4.04657, 0.18630), 0.08: (1.38127, 4.60265, 0.20631),
    0.09: (1.37478, 5.15322, 0.22607), 0.10: (1.36803, 5.69787, 0.24562),
    0.11: (1.36103, 6.23618, 0.26493), 0.12: (1.35379, 6.76769, 0.28400),
    0.13: (1.34631, 7.29191, 0.30281), 0.14: (1.33860, 7.80835, 0.32136),
    0.15: (1.33068, 8.31645, 0.33961),
}
# Table 2.7: Delta s (m) -> open-loop eigenvalues (lambda_1, lambda_2, lambda_3)
EIGENVALUES = {
    0.01: (2.22296, 0.41410, 0.80379), 0.02: (2.72507, 0.27021, 0.80370),
    0.03: (3.34688, 0.13563, 0.80300), 0.04: (4.05128, 0.01966, 0.80206),
    0.05: (4.82735, -0.07869, 0.80096), 0.06: (5.66859, -0.16194, 0.79975),
    0.07: (6.56926, -0.23254, 0.79843), 0.08: (7.52346, -0.29266, 0.79702),
    0.09: (8.52493, -0.34411, 0.79549), 0.10: (9.56699, -0.38835, 0.79387),
    0.11: (10.64256, -0.42659, 0.79213), 0.12: (11.74425, -0.45981, 0.79026),
    0.13: (12.86440, -0.48881, 0.78828), 0.14: (13.99513, -0.51425, 0.78616),
    0.15: (15.12842, -0.53666, 0.78389),
}
LINEAR_BAND_X = (1.2e-4, 2.0e-4, 10e-4)             # Table 2.4: theta, ldot, thetadot
LINEAR_BAND_U = 0.2e-4                              # Table 2.4: Delta s, m

# (2.20): the linear return map at Delta s = 0.05 m, about the fixed point of Table 2.3
LINEAR_X = np.array([1.39924, 2.91937, 0.14544])
LINEAR_A = np.array([[1.7115, -0.0325, 0.9007], [0.9110, 0.7947, 0.2425], [6.2283, -0.0661, 3.0436]])
LINEAR_B = np.array([[0.3743], [11.6734], [3.0052]])

# --- section 2.3: the validation tests -----------------------------------------------------
DROP_LANDING_LOSS_J = 0.441                         # Test 2: in-place drop from y_b = 0.8 m
NATURAL_TAKEOFF_LENGTH = 0.6534                     # Test 5: l at a take-off without the stop, m

# --- chapter 3: the linear actuator --------------------------------------------------------
LQR_Q = np.diag([1.0, 1.0, 10.0])                   # (3.7)
LQR_R = 200.0                                       # (3.7)
LQR_GAIN = np.array([2.9849, -0.0537, 1.5014])      # (3.7): K_p
LQR_POLES = (0.2068, 0.4158, -0.07488)              # (3.7): eig(A - B K_p)
OBSERVER_POLES = (0.05, 0.01, 0.10)                 # Table 3.1
PREDICTOR_GAIN_THETA = np.array([5.3896, 33.8895, 20.3974])    # Table 3.1, predictor, theta
CURRENT_GAINS = {                                   # Table 3.1, current observer per measurement
    "theta": np.array([1.0002, 39.8134, 5.5207]),
    "ldot": np.array([2.6118, 1.0002, 9.1366]),
    "thetadot": np.array([0.3390, -3.5370, 1.0002]),
}
OPTIMAL_W = np.diag([1.0, 1e-5, 0.022])             # (3.23): the optimal feedback's cost
OPTIMAL_BOUNDS = (-0.05, 0.10)                      # 3.4.3: [U_l, U_u] of Delta u, m
CANONICAL_T = np.array([[-0.8040, 0.8906, 0.3743],  # 3.5.3: x = T zeta
                        [-3.9324, -54.4367, 11.6734],
                        [1.2594, -5.9727, 3.0052]])
# (3.21), (3.22): the Taylor model's D1 and D2, transposed (one row per term of f1, f2)
TAYLOR_D1_T = [[0.3340, -8.2283, 0.1953], [-0.0196, 0.0478, -0.0469], [0.0681, -0.3864, 0.1439],
               [-1.1366, 184.4792, 25.5165], [0.2455, 0.3571, 1.7055], [0.2482, -1.9287, 0.4868],
               [-2.4387, -2.9485, -10.3435], [0.3235, 0.1713, 1.1102], [0.0686, -3.1985, -0.0456],
               [-0.5362, -0.5322, -2.8194]]
TAYLOR_D2_T = [[-5.7708, -4.1363, -26.465], [-0.0048, -0.03500, -0.0330], [0.0033, -0.0065, -0.0524],
               [8.8853, -2209.8, -298.95], [0.2328, -2.9639, 0.2281], [-2.8171, -2.0782, -10.728],
               [-0.56957, 34.055, 1.1922], [0.0135, 0.0083, -0.0074], [0.0524, 0.0746, 0.3114],
               [0.0168, 1.5013, 0.2919], [-0.7360, -0.5025, -2.5913], [0.0493, -0.5115, 0.0716],
               [0.0176, 1.6039, 0.2460], [21.642, -28.514, 22.207], [-0.0423, -24.56, -3.5441],
               [8.4278, -8.8263, 5.5852], [0.1591, -1.4489, 0.2791], [-0.5060, 0.1950, -2.6961],
               [-0.2299, 7.3361, -0.1130], [-0.357, -0.1845, -1.6071]]
SWITCHING_F1 = np.array([0.0860, -0.6226])          # 3.5.3
SWITCHING_VECTOR = np.array([0.5052, -0.0173, 0.3369])   # 3.5.3: G
SWITCHING_POLES = (0.2068, 0.4158)                  # 3.5.3: the two dominant LQR poles
GAO_LAW = dict(eps=1e-4, q=0.7, tau=1.0)            # 3.5.3 and 4.5: Gao's reaching law
SATURATION_EPS = 1e-3                               # 3.5.3: eps of (3.43)
DISTURBANCE_BOUND = 0.31                            # 3.5.3: gamma of (3.42), printed
# 3.5.3: the saturation law's K and phi, as printed ("phi = 1.701, K = 0.7021, Delta t = 1,
# eps = 0.001").  They follow from no gamma by (3.43) (K = gamma + 2e-3 and phi >= gamma +
# 1e-3 would need gamma = 0.700 and phi >= 0.701); they are the law's design data.
SATURATION_LAW = dict(K=0.7021, phi=1.701)

# --- chapter 4: the reaction wheel ---------------------------------------------------------
TORQUE_B = {                                        # Table 4.1: B of theta, ldot, thetadot
    "step": np.array([0.1509, 0.0312, 0.4813]),
    "quadratic": np.array([0.1006, 0.0208, 0.3209]),
    "square": np.array([0.0798, 0.0191, 0.2411]),
    "triangle": np.array([0.0138, 0.0044, 0.0364]),
}
WHEEL_B = TORQUE_B["step"].reshape(3, 1)            # (4.12): the step profile's column
ROTOR_GAIN = 52.0                                   # (4.13): T_a / I_r
WHEEL_LQR_Q = np.diag([100.0, 1.0, 5.0, 1.0])       # (4.15)
WHEEL_LQR_R = 5000.0                                # (4.15)
WHEEL_LQR_GAIN = np.array([13.3564, -0.2181, 6.7144, 0.0020])  # (4.15)
WHEEL_LQR_POLES = (0.2071, -0.0787, 0.8010, 0.4869)            # (4.15)
WHEEL_SWITCHING_VECTOR = np.array([5.2774, -0.0060, 0.6285, 0.0019])   # 4.5
WHEEL_SATURATION_LAW = dict(K=0.3120, phi=1.7601)   # 4.5: with "gamma = 0.31, as in 3.5.3"
WHEEL_OPTIMAL_W = np.diag([10.0, 0.005, 0.05])      # (4.16)
# 4.4: the wheel's Taylor model, D1 and D2 transposed (one row per term of f1, f2 of the
# states and the torque), as printed, with one reading: the fifth row of D1 (the theta-ldot
# term) is printed 0.02455 in its first entry where chapter 3's (3.21) prints 0.2455 for the
# same term of the same map, and a model computed afresh gives 0.2456; a dropped digit, read
# here as 0.2455.  The other state-only rows agree with chapter 3's within 1e-3.  The printed
# D2 has torque-cubic and torque-squared-state rows far larger than a model computed afresh
# gives (the fourth row, tau^3: [-0.0451, 5.9674, 0.9272] against about [0.002, 0.001, 0.006]);
# the thesis's optimal law ran on this model.
WHEEL_TAYLOR_D1_T = [[0.3339, -8.2284, 0.1950], [-0.0197, 0.0478, -0.0470], [0.0681, -0.3864, 0.1440],
                     [0.0016, 0.0059, 0.0063], [0.2455, 0.3571, 1.7055], [0.2485, -1.9287, 0.4876],
                     [0.0510, -0.1443, 0.1353], [0.3242, 0.1716, 1.1122], [0.0731, 0.0342, 0.2380],
                     [0.0109, -0.0160, 0.0313]]
WHEEL_TAYLOR_D2_T = [[-5.7681, -4.0440, -26.4422], [-0.0058, -0.0761, -0.0430], [0.0033, -0.0066, -0.0524],
                     [-0.0451, 5.9674, 0.9272], [0.2299, -3.0807, 0.2002], [-2.8194, -2.0850, -10.7354],
                     [-0.4510, -0.1095, -1.5150], [0.0156, 0.0623, 0.0073], [0.0527, 0.0764, 0.3128],
                     [0.0118, 0.0649, 0.0833], [-0.7371, -0.5012, -2.5937], [0.0494, -0.5128, 0.0717],
                     [0.0223, 0.0116, 0.0609], [0.0035, -0.7448, -0.1197], [-0.0014, -0.1638, -0.0428],
                     [0.0083, -0.0619, 0.0066], [0.1593, -1.4535, 0.2792], [0.0323, -0.2556, 0.0680],
                     [-0.0587, -0.0569, -0.2180], [0.0088, -0.0767, 0.0165]]
WHEEL_TORQUE_BOUNDS = (-4.0, 4.0)                   # 4.4: [U_l, U_u] of tau, N m

# --- chapter 5: both actuators -------------------------------------------------------------
DUAL_B = np.array([[0.3743, 0.1509], [11.6735, 0.0312], [3.0053, 0.4813]])   # (5.3)
DUAL_POLES = (0.5, 0.6, 0.2)                        # 5.3
DUAL_GAIN = np.array([[0.1560, 0.0234, -0.0073], [6.8880, -0.2222, 6.0421]])  # (5.9)
DUAL_SLIDING_POLE = 0.6                             # 5.4
DUAL_GAO_LAW = dict(eps=(0.01, 0.001), q=(0.3, 0.7), tau=1.0)   # 5.4
DUAL_SATURATION_LAW = dict(K=(0.3120, 0.3120), phi=(0.6, 0.6))  # 5.4
DUAL_SWITCHING_MATRIX = np.array([[0.3708, -0.9481, -0.3765], [6.7995, 0.0747, -1.1370]])  # (5.4)

# --- basins of attraction: the largest surviving step H, m (UAN, DAN, UDTN, DUTN) -----------
# Tables 3.2-3.4, 4.3, 4.4, 5.1 and the text of 5.3, keyed by the name of the controller the
# thesis ran (`BASINS.get(name)` is None for every other: the receding-horizon laws, and
# this project's own variants of the thesis's laws).
#
# Table 4.3 prints its two columns the other way round from the rest of the thesis: the text
# of 4.3 and the caption of Fig. 4.3 give the classical (LQR) controller 0.29, -0.46, 0.33,
# -0.73 m, and the caption of Fig. 4.4 gives the optimal controller 0.29, -0.44, 0.33,
# -0.67 m, while the table's classical column reads -0.44, -0.67 and its optimal column
# -0.46, -0.73.  The text and the captions are used here: they agree with each other and with
# the figures they caption (the closed loops drawn at those heights), and the runs side with
# them (the LQR's no-saturation basins come out -0.465 and -0.730 m).
BASINS = {
    "lqr": dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065),            # Table 3.3
    "pole": dict(UAN=0.043, DAN=-0.058, UDTN=0.030, DUTN=-0.065),           # 3.2.1: same gain
    "current-theta": dict(UAN=0.0030, DAN=-0.0037, UDTN=0.0024, DUTN=-0.0021),   # Table 3.2
    "current-ldot": dict(UAN=2e-7, DAN=-4e-7, UDTN=2e-7, DUTN=-2e-7),       # Table 3.2
    "current-thetadot": dict(UAN=0.0018, DAN=-0.0032, UDTN=0.0018, DUTN=-0.0015),  # Table 3.2
    "optimal": dict(UAN=0.22, DAN=-0.06, UDTN=0.05, DUTN=-0.08),            # Table 3.3
    "dsmc-gao": dict(UAN=0.052, DAN=-0.052, UDTN=0.035, DUTN=-0.070),       # Table 3.4
    "dsmc-sat": dict(UAN=0.066, DAN=-0.048, UDTN=0.044, DUTN=-0.075),       # Table 3.4
    "wheel-lqr": dict(UAN=0.29, DAN=-0.46, UDTN=0.33, DUTN=-0.73),          # 4.3's text, Fig. 4.3
    "wheel-optimal": dict(UAN=0.29, DAN=-0.44, UDTN=0.33, DUTN=-0.67),      # Fig. 4.4's caption
    "wheel-dsmc-gao": dict(UAN=0.29, DAN=-0.50, UDTN=0.33, DUTN=-0.77),     # Table 4.4
    "wheel-dsmc-sat": dict(UAN=0.29, DAN=-0.50, UDTN=0.33, DUTN=-0.81),     # Table 4.4
    "dual-pole-thesis": dict(UAN=0.31, DAN=-0.80, UDTN=0.33, DUTN=-0.75),   # 5.3
    "dual-dsmc-gao": dict(UAN=0.30, DAN=-0.85, UDTN=0.33, DUTN=-0.54),      # Table 5.1
    "dual-dsmc-sat": dict(UAN=0.29, DAN=-0.81, UDTN=0.29, DUTN=-0.50),      # Table 5.1
}
