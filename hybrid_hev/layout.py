"""The one definition of the state vector, the discrete state, the event memory and the signals.

Flows, guards, resets and the trace all index by these names. Integers at module level are
compile-time constants for the compiled model.
"""

# Continuous state x: dynamic part (error-controlled) ...
X_W_E = 0        # engine (crankshaft) speed [rad/s]
X_W_IN = 1       # gearbox input shaft with clutch disc (and EM when synchronized) [rad/s]
X_W_T = 2        # gearbox output shaft [rad/s]
X_W_F = 3        # final-drive output [rad/s]
X_W_W = 4        # wheels (vehicle speed / wheel radius) [rad/s]
X_PHI_P = 5      # propeller-shaft twist [rad]
X_PHI_D = 6      # drive-shaft twist [rad]
X_W_EM = 7       # EM rotor speed [rad/s]
X_I_EM = 8       # EM current [A]
X_SOC = 9        # battery state of charge [-]
X_Z_DRIVER = 10  # driver PI integral [m/s^2]
X_Z_ENGINE = 11  # engine speed-controller integral [N m]
X_P_IM = 12      # intake manifold pressure [Pa]
X_FILM = 13      # wall-wetting fuel film in the intake ports [kg]
X_LAMBDA_DELAY = 14   # Pade state of the lambda sensor's transport delay [-]
X_LAMBDA_SENSOR = 15  # lambda sensor reading [-]
X_Z_LAMBDA = 16  # lambda controller integral (fuel trim) [-]
N_DYNAMIC = 17
# ... and quadratures (integrals of power and of mass flows, not error-controlled)
X_FUEL = 17      # fuel injected, eq. 2.21 [kg]
X_DISTANCE = 18  # distance travelled [m]
X_E_SLIP = 19    # clutch slip dissipation, eq. 2.9-2.10 [J]
X_E_BRAKE = 20   # friction-brake dissipation [J]
X_E_RESIST = 21  # aerodynamic and rolling-resistance work [J]
X_E_GRADE = 22   # potential energy gained on grades [J]
X_E_DAMP = 23    # viscous losses: shafts, gearbox, bearings, rotor drag [J]
X_E_EM_LOSS = 24  # EM copper loss [J]
X_E_BAT_LOSS = 25  # battery internal-resistance loss [J]
X_E_ECH = 26     # electrochemical energy drawn from the battery [J]
X_E_ICE = 27     # engine brake work, integral of T_ICE * w_ICE [J]
X_CO_ENGINE_OUT = 28   # CO before the catalyst [kg]
X_NOX_ENGINE_OUT = 29  # NOx before the catalyst [kg]
X_HC_ENGINE_OUT = 30   # HC before the catalyst [kg]
X_CO_TAILPIPE = 31     # CO after the catalyst [kg]
X_NOX_TAILPIPE = 32    # NOx after the catalyst [kg]
X_HC_TAILPIPE = 33     # HC after the catalyst [kg]
N_STATE = 34

STATE_NAMES = ("w_e_rad_s", "w_in_rad_s", "w_t_rad_s", "w_f_rad_s", "w_w_rad_s", "phi_p_rad", "phi_d_rad",
               "w_em_rad_s", "i_em_a", "soc", "z_driver_mps2", "z_engine_nm", "p_im_pa", "fuel_film_kg",
               "lambda_delay", "lambda_sensor", "z_lambda", "fuel_kg", "distance_m",
               "e_slip_j", "e_brake_j", "e_resist_j", "e_grade_j", "e_damp_j", "e_em_loss_j", "e_bat_loss_j",
               "e_ech_j", "e_ice_j", "co_engine_out_kg", "nox_engine_out_kg", "hc_engine_out_kg", "co_tailpipe_kg",
               "nox_tailpipe_kg", "hc_tailpipe_kg")

# Discrete state d (integers)
D_MODE = 0          # powertrain mode, thesis Table 2.3 numbering (1..8)
D_CLUTCH = 1        # clutch substate: CLUTCH_OPEN, CLUTCH_SLIPPING, CLUTCH_LOCKED
D_GEAR = 2          # engaged gear, 0 = neutral
D_SHIFT_TARGET = 3  # gear being synchronized during a shift, 0 = no shift in progress
D_EM_SYNC = 4       # EM synchronizer (synchronizer 1) engaged: 0/1
D_ICE_ON = 5        # engine running: 0/1
D_HELD = 6          # car held at standstill by the brakes: 0/1
N_DISCRETE = 7

CLUTCH_OPEN = 0
CLUTCH_SLIPPING = 1
CLUTCH_LOCKED = 2
CLUTCH_NAMES = ("open", "slipping", "locked")

# Event memory q (floats set by resets, read by guards)
Q_SHIFT_END = 0      # time the running shift's synchronization completes [s]
Q_PENDING_SINCE = 1  # time the clutch began waiting to engage [s]
Q_SLIP_SIGN = 2      # sign of the slip speed when the slip phase began [-]
Q_SLIP_REVERSED_AT = 3  # time the running slip phase last reversed direction, -inf if it has not [s]
N_MEMORY = 4

# Signals: the named quantities guards compare with thresholds
S_TIME = 0           # t [s]
S_SPEED = 1          # vehicle speed [m/s]
S_SOC = 2            # state of charge [-]
S_SLIP = 3           # clutch slip speed w_ICE - w_in [rad/s]
S_SLIP_DIRECTED = 4  # slip speed times its sign at the start of the slip phase [rad/s]
S_ABS_SLIP = 5       # |slip speed| [rad/s]
S_LOCK_MARGIN = 6    # T_fmax - |torque the clutch must carry to stay locked| [N m]
S_DEMAND = 7         # driver's demanded tractive force at the wheels [N]
S_W_IN = 8           # input-shaft speed [rad/s]
S_REF_SPEED = 9      # drive-cycle reference speed [m/s]
S_W_E = 10           # engine speed [rad/s]
S_W_IN_WHEELS = 11   # input-shaft speed the wheels set through the gear, w_w i_f i_g (in neutral: w_in) [rad/s]
N_SIGNAL = 12

SIGNAL_NAMES = ("t", "v", "SOC", "slip", "slip (directed)", "|slip|", "lock margin", "demand", "w_in", "v_ref",
                "w_ICE", "w_in(wheels)")
SIGNAL_UNITS = ("s", "m/s", "", "rad/s", "rad/s", "rad/s", "N m", "N", "rad/s", "m/s", "rad/s", "rad/s")

# Auxiliary outputs of the model (trace columns that are not states)
A_T_ICE = 0       # engine torque [N m]
A_T_EM = 1        # EM torque [N m]
A_T_CLUTCH = 2    # clutch torque [N m]
A_P_SLIP = 3      # clutch dissipated power [W]
A_F_BRAKE = 4     # friction-brake force [N]
A_F_DEMAND = 5    # demanded tractive force [N]
A_V_REF = 6       # reference speed [m/s]
A_U_EM = 7        # EM voltage [V]
A_I_BAT = 8       # battery current, discharge positive [A]
A_THROTTLE = 9    # throttle [-]
A_T_PROP = 10     # propeller-shaft torque [N m]
A_T_DRIVE = 11    # drive-shaft torque [N m]
A_FUEL_RATE = 12  # injected fuel mass flow [kg/s]
A_AIR_FLOW = 13   # air mass flow into the cylinders [kg/s]
A_LAMBDA = 14     # exhaust air/fuel equivalence ratio, eq. 2.23 [-]
A_FIRING = 15     # share of firing cylinders (0 on fuel cut) [-]
N_AUX = 16
AUX_NAMES = ("t_ice_nm", "t_em_nm", "t_clutch_nm", "p_slip_w", "f_brake_n", "f_demand_n", "v_ref_mps", "u_em_v",
             "i_bat_a", "throttle", "t_prop_nm", "t_drive_nm", "fuel_rate_kg_s", "air_flow_kg_s", "lambda",
             "firing_share")

# Powertrain modes, numbered as in thesis Table 2.3
MODE_STANDSTILL = 1
MODE_STANDSTILL_CHARGING = 2
MODE_ICE = 3
MODE_ELECTRIC = 4
MODE_HYBRID = 5
MODE_CHARGING = 6
MODE_BRAKING = 7
MODE_COASTING = 8

STRATEGY_HYBRID = 0
STRATEGY_ICE = 1
STRATEGY_ELECTRIC = 2
