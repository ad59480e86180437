# Where the default campaign's heading-median losses come from (Case 1 at 8 m/s and Case 2, where
# the heading reference keeps moving): FT-LTVMPC with integral action on the e_psi tube error as
# well, and with a faster ancillary law (LQR input weight 100 x R instead of 300 x R), paired
# against LTVMPC on seeds 10-13 (not used by the default campaign).
# awoisv-campaign docs/campaigns/heading_probe.yaml --out results/campaign/heading_probe
campaign:
  name: heading_probe
  baseline: ltvmpc
  controllers:
    ltvmpc: {controller: ltvmpc}
    ft-ltvmpc: {controller: ft-ltvmpc}
    ft_heading_integral: {controller: ft-ltvmpc, mpc: {feedback_integral_weight: [10.0, 10.0]}}
    ft_heading_integral_1e3: {controller: ft-ltvmpc, mpc: {feedback_integral_weight: [10.0, 1000.0]}}
    ft_heading_integral_1e4: {controller: ft-ltvmpc, mpc: {feedback_integral_weight: [10.0, 10000.0]}}
    ft_fast_feedback: {controller: ft-ltvmpc, mpc: {feedback_input_weight: 100.0}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
  seeds: [10, 11, 12, 13]
  duration: null
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    steer_lag_0.15: {steer_time_constant: 0.15}
  metrics: [lateral_error_median_m, lateral_error_max_m, heading_error_median_deg,
            heading_error_max_deg, input_smoothness_sigma_avg, solver_failures]
  comparisons:
    - {metric: lateral_error_median_m, tolerance: 0.0}
    - {metric: heading_error_median_deg, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.10}
    - {metric: input_smoothness_sigma_avg, tolerance: 0.0}
