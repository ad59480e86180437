# Does linearising at the predicted point (linearization_point predicted: prepared after the
# previous command, real-time iteration) change the closed loop against linearising at the
# measured point (the paper)? Same runs with both, paired; FT-LTVMPC and LTVMPC (`auto`, the
# default, chose predicted for the tube variants and measured for LTVMPC from these runs).
# awoisv-campaign docs/campaigns/linearization_point.yaml --out results/campaign/linearization_point
campaign:
  name: linearization_point
  baseline: ft-ltvmpc_measured
  controllers:
    ft-ltvmpc: {controller: ft-ltvmpc, mpc: {linearization_point: predicted}}
    ft-ltvmpc_measured: {controller: ft-ltvmpc, mpc: {linearization_point: measured}}
    ltvmpc: {controller: ltvmpc, mpc: {linearization_point: predicted}}
    ltvmpc_measured: {controller: ltvmpc, mpc: {linearization_point: measured}}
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
    - {metric: heading_error_median_deg, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.02}
