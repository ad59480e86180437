# Default robustness campaign (awoisv-campaign config/campaign_default.yaml): the paper's Cases 1-3
# x 10 measurement-noise seeds x a set of truth-plant perturbations, LTVMPC as the paired baseline.
# Perturbation keys apply on top of config/plant.yaml (whose own parameter errors stay in force):
#   mass, yaw_inertia, cornering_stiffness, friction: factors on the plant's *_scale (-)
#   steer_time_constant: s, steer_rate_max: deg/s (the truth plant's steering actuators)
#   transport_delay_steps: control periods (20 ms) between controller output and plant input
#   noise_scale: factor on every measurement-noise standard deviation (-)
# Full size: 3 x 10 x 8 x 3 = 720 runs (about 6 h of CPU at ~30 s per run; hours on 2 cores).
campaign:
  name: default
  baseline: ltvmpc
  controllers:                   # label -> controller and config/mpc.yaml overrides
    ltvmpc: {controller: ltvmpc}
    t-ltvmpc: {controller: t-ltvmpc}
    ft-ltvmpc: {controller: ft-ltvmpc}
  scenarios:
    case1_v8: {scenario: case1, speed: 8.0}
    case2: {scenario: case2}
    case3: {scenario: case3}
  seeds: {first: 0, count: 10}
  duration: null                 # s; null = the scenario's own stop rule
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
  comparisons:                   # win: controller < baseline, or <= baseline x (1 + tolerance)
    - {metric: lateral_error_median_m, tolerance: 0.0}
    - {metric: heading_error_median_deg, tolerance: 0.0}
    - {metric: lateral_error_max_m, tolerance: 0.10}
    - {metric: input_smoothness_sigma_avg, tolerance: 0.0}
  quick:                         # --quick: a reduced campaign for development and smoke checks
    seeds: [0, 1, 2]
    duration: 20.0
    perturbations:
      nominal: {}
      stiffness_0.7: {cornering_stiffness: 0.7}
      steer_lag_0.15: {steer_time_constant: 0.15}
      delay_2: {transport_delay_steps: 2}
