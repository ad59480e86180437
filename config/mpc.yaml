# Path-tracking controller parameters (paper Table 3 defaults), ROS 2 param file of node mpc_solver.
# The ROS-free core reads the same file (awoisv_ros.control.MpcConfig.from_yaml).
mpc_solver:
  ros__parameters:
    controller: ft-ltvmpc          # ltvmpc | t-ltvmpc | ft-ltvmpc | nmpc | cmpc
    control_period: 0.02           # s, 50 Hz
    mpc_period: 0.25               # s, T_mpc
    horizon: 20                    # stages
    q_diag: [0.0, 10.0, 11.7, 0.0, 0.0]    # weights on [s (1/m^2), d (1/m^2), e_psi, beta, r (1/rad^2)]
    r_diag: [19.1, 19.1]                   # weights on [theta_R, beta_R] (1/rad^2)
    pf_diag: [0.0, 3.3, 3.9, 0.0, 0.0]     # terminal weights, as q_diag
    input_reference: feedforward   # feedforward: R weighs u - u_ff(kappa, e_psi_ref); absolute: R weighs u
    actuator_model: none           # none: inputs act at once (the paper) | lag: steering lag state (vehicle steer_time_constant, steer_rate_max) predicted over its dead time
    delay_compensation_steps: 0    # control periods of transport delay predicted forward over the inputs already sent (0 = off, the paper)
    beta_band: 0.17453292519943295 # rad, |beta - beta_R| <= 10 deg (soft)
    r_max: 0.3                     # rad/s, |r| bound (soft)
    steer_rate_max: 1.5707963267948966  # rad/s, wheel steering rate bound (90 deg/s)
    input_limit: 1.5533430342749532     # rad, |theta_R|, |beta_R| <= 89 deg (open interval (-pi/2, pi/2))
    losm_margin: 0.3               # m, ICR kept at |C0| >= M/2 + margin (LoSM)
    terminal_d: 1.0                # m, terminal set half-width on d (soft)
    terminal_e_psi: 0.35           # rad, terminal set half-width on e_psi - e_psi_ref (soft)
    slack_quadratic: 100.0         # weight on squared soft-constraint violation
    slack_linear: 10.0             # weight on soft-constraint violation (exact penalty)
    osqp_eps_abs: 0.001            # OSQP absolute tolerance
    osqp_eps_rel: 0.001            # OSQP relative tolerance
    osqp_max_iter: 400             # OSQP iteration cap
    accept_residual: 0.01          # accept an iteration-/time-capped OSQP iterate with primal and dual residuals below this
    osqp_time_limit: 0.0           # s, OSQP wall-time cap per solve (0 = none: offline runs stay load-independent; the iteration cap bounds the time)
    qp_backend: osqp-direct        # osqp-direct: per-step calls to OSQP's extension solver (fast path) | osqp: OSQP's public API (reference, same solutions)
    # tube (T-LTVMPC, FT-LTVMPC)
    feedback_gain: lqr             # lqr: DARE gain at the control period (docs/control.md) | paper: -K_e of Table 3
    feedback_input_weight: 300.0   # -, LQR input weight = r_diag x this (keeps the 50 Hz feedback below the steering actuators' bandwidth)
    feedback_integral_weight: [10.0, 0.0]  # LQR weights on the integrals of the d (1/(m s)^2) and e_psi (1/(rad s)^2) tube errors (0 = no integral action)
    integral_limit: 0.1            # rad, anti-windup: |K_i z| per input at most this
    integral_leak_time: 2.0        # s, time constant of the integrators' leak (0 = pure integrators)
    k_e: [0.0, 0.35, 4.66, 0.05, 1.27, 0.0, 3.09, 2.12, 1.66, 0.02]  # 2x5 row-major, Table 3
    noise_bound: [0.0, 0.075, 0.022, 0.022, 0.009]   # M_e: disturbance box on [s, d, e_psi, beta, r]
    tube_reset_factor: 3.0         # re-centre the nominal state when |e_i| > factor * tube half-width
    nominal_correction_time: 0.0   # s, time constant with which the nominal state is pulled towards the measurement (x_bar += T/this e; 0 = off, the paper's tube)
    max_tightening: 0.5            # -, tube tightening capped at this fraction of each bound
    # filter (FT-LTVMPC)
    kalman_process_var: [0.001, 0.001, 0.0003, 0.0003, 0.0003]   # Q_k diagonal
    kalman_measurement_var: [0.0056, 0.0056, 0.00048, 0.00048, 0.000081]  # R_k diagonal (M_e^2)
    hysteresis: [0.0, 0.01, 0.003, 0.003, 0.002]   # epsilon_i of Eq. 51 on [s, d, e_psi, beta, r]
    # measurement validation (refused outside: safe command)
    max_abs_d: 20.0                # m
    max_abs_r: 3.0                 # rad/s
    max_abs_speed: 30.0            # m/s
    safe_deceleration: 1.0         # m/s^2, demanded when refusing or failing
    max_fallback_steps: 12         # control steps on the shifted previous solution before safe stop
