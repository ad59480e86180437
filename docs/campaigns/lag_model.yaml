# The default campaign's cases and plant perturbations with the steering actuator in the
# prediction (actuator_model: lag) for both LTVMPC and FT-LTVMPC, paired (same prediction model):
# does the tube's standing against LTVMPC change when both know the actuator? Seeds 10-13 (not
# used by the default campaign's 0-9), full length.
# awoisv-campaign docs/campaigns/lag_model.yaml --out results/campaign/lag_model
campaign:
  name: lag_model
  baseline: ltvmpc_lag
  controllers:
    ltvmpc_lag: {controller: ltvmpc, mpc: {actuator_model: lag}}
    ft-ltvmpc_lag: {controller: ft-ltvmpc, mpc: {actuator_model: lag}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
    case3: {scenario: case3}
  seeds: [10, 11, 12, 13]
  duration: null
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    steer_lag_0.15: {steer_time_constant: 0.15}
    steer_rate_45: {steer_rate_max: 45.0}
    delay_2: {transport_delay_steps: 2}
    heavy_1.2: {mass: 1.2, yaw_inertia: 1.2}
    friction_0.6: {friction: 0.6}
    combined: {cornering_stiffness: 0.7, steer_time_constant: 0.15, transport_delay_steps: 2,
               mass: 1.2, yaw_inertia: 1.2, noise_scale: 1.5}
  metrics: [lateral_error_median_m, lateral_error_max_m, heading_error_median_deg,
            heading_error_max_deg, input_smoothness_sigma_avg, solver_failures]
  comparisons:
    - {metric: lateral_error_median_m, tolerance: 0.0}
    - {metric: heading_error_median_deg, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.10}
    - {metric: input_smoothness_sigma_avg, tolerance: 0.0}
