# Does switching off OSQP's Ruiz scaling (osqp_scaling 0; it is rerun on every matrix update and
# is about 12 % of an FT-LTVMPC step) change the closed loop? Same runs with the default (10) and
# with 0, paired; solver failures and iteration counts next to the tracking metrics.
# awoisv-campaign docs/campaigns/osqp_scaling.yaml --out results/campaign/osqp_scaling
campaign:
  name: osqp_scaling
  baseline: ft-ltvmpc
  controllers:
    ft-ltvmpc: {controller: ft-ltvmpc}
    ft-ltvmpc_scaling_0: {controller: ft-ltvmpc, mpc: {osqp_scaling: 0}}
    ltvmpc: {controller: ltvmpc}
    ltvmpc_scaling_0: {controller: ltvmpc, mpc: {osqp_scaling: 0}}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
    case3: {scenario: case3}
  seeds: [0, 1, 2]
  duration: null
  perturbations:
    nominal: {}
    stiffness_0.7: {cornering_stiffness: 0.7}
    combined: {cornering_stiffness: 0.7, steer_time_constant: 0.15, transport_delay_steps: 2,
               mass: 1.2, yaw_inertia: 1.2, noise_scale: 1.5}
  metrics: [lateral_error_median_m, lateral_error_max_m, heading_error_median_deg,
            heading_error_max_deg, input_smoothness_sigma_avg, solver_failures, iterations_median,
            iterations_max]
  comparisons:
    - {metric: lateral_error_median_m, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.02}
    - {metric: iterations_max, tolerance: 0.0}
