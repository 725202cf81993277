"""Plant state (``S_*``, then the transport-delay ring buffer after ``S_LEN``) and outputs (``O_*``)."""

S_P_IC = 0        # pressure after intercooler, true [kPa]
S_P_IM = 1        # intake manifold pressure [kPa]
S_P_EM = 2        # exhaust manifold pressure [kPa]
S_W_TC = 3        # turbo shaft speed [rad/s]
S_P_AC = 4        # pressure after compressor, algebraic, previous step [kPa]
S_P_BC = 5        # pressure before compressor, algebraic, previous step [kPa]
S_X1 = 6          # eq. 2.6 filter states [%]
S_X2 = 7
S_U_HELD = 8      # duty seen through the hysteresis play [%]
S_N_CACHE = 9     # engine speed the cached eq. 2.1/2.6 coefficients belong to [rpm]
S_E = 10          # exp(-dt/T) of eq. 2.6
S_H = 11          # dt/T of eq. 2.6
S_BETA = 12       # beta of eq. 2.6
S_P_SENS = 13     # lagged p_ic sensor value without pulsation [kPa]
S_LAG_E = 14      # exp(-dt/tau) of the sensor lag (0 = no lag)
S_PHASE = 15      # exhaust pulsation phase [rad]
S_DELAY_IDX = 16  # ring buffer index
S_DT = 17         # internal step [s]
S_TIME = 18       # plant time [s]
S_K = 19          # cached k(N) of eq. 2.1 times the gain ratio [%/kPa]
S_P0 = 20         # cached p0(N) of eq. 2.1 [kPa]
S_E_CLOSE = 21    # exp(-dt/T) of eq. 2.6 while closing (T times actuator.dynamics_close_ratio)
S_H_CLOSE = 22    # dt/T of eq. 2.6 while closing
S_SLOW = 23       # state of the slow position mode [%]
S_SLOW_E = 24     # exp(-dt/T_slow) of the slow mode
S_LEN = 25

O_P_IC = 0        # measured p_ic: true + bias, lagged, plus pulsation [kPa]
O_P_IM = 1
O_P_AC = 2
O_P_BC = 3
O_P_WG = 4        # actuator pressure after the transport delay [kPa]
O_WG_POS = 5      # wastegate position [%]
O_M_AIR = 6       # air mass flow through filter and compressor [kg/s]
O_W_TC = 7        # [rad/s]
O_P_EM = 8        # [kPa]
O_P_IC_TRUE = 9   # p_ic without sensor effects [kPa]
O_P_SENS = 10     # measured p_ic without pulsation [kPa]
O_M_CYL = 11      # cylinder air flow [kg/s]
O_T_AC = 12       # compressor outlet temperature [K]
O_LEN = 13

OUTPUT_NAMES = ("p_ic", "p_im", "p_ac", "p_bc", "p_wg", "wg_pos", "m_air", "w_tc", "p_em", "p_ic_true",
                "p_ic_smooth", "m_cyl", "T_ac")
"""Name of each output index, schema names first."""
