# Truth plant (awoisv_ros.sim.TruthPlant): the "real vehicle" the controllers are tested against.
# It deliberately differs from the controller's v-beta-r model (Fiala tire, static loads, no
# actuators); docs/plant.md gives every equation. Units in the comments; every effect can be
# switched off. Loaded by PlantConfig.from_yaml (a top-level `plant:` mapping or the bare mapping;
# keys left out keep their defaults, unknown keys are an error).
plant:
  # --- integration and randomness ---
  dt: 0.002                      # s, fixed RK4 step (must be <= 0.002, i.e. >= 500 Hz; 0.001 changes positions by < 0.3 mm over 20 s)
  seed: 0                        # -, seed of the numpy Generator used for measurement noise

  # --- effects (true = on) ---
  steering_actuators: true       # per-wheel first-order lag (steer_time_constant), rate and angle limits
  load_transfer: true            # dynamic longitudinal and lateral load transfer (else static loads)
  combined_slip: true            # Fx/Fy interaction (MF cosine weighting + friction ellipse)
  tire_model: magic_formula      # 'magic_formula' (Pacejka) or 'fiala' (lateral force of awoisv_ros.tire)

  # --- parameter error: plant value = vehicle-file value x factor (the controller keeps the file's) ---
  mass_scale: 1.08               # -, payload heavier than the controller believes
  yaw_inertia_scale: 1.12        # -, inertia grows more than mass (payload far from the CG)
  cornering_stiffness_scale: 0.9 # -, tire stiffness at the nominal load is 10 % below the data sheet
  friction_scale: 0.95           # -, road grip 5 % below the controller's mu

  # --- tire transient and low-speed behaviour ---
  relaxation_length_lon: 0.3     # m, longitudinal relaxation length sigma_x
  relaxation_length_lat: 0.6     # m, lateral relaxation length sigma_y
  slip_speed_floor: 0.1          # m/s, v_small: floor of the slip denominators
  low_speed_damping_speed: 1.0   # m/s, below this |v_lon| the contact-patch damping fades in
  low_speed_damping_lon: 15000.0 # N s/m per tire, damping of the longitudinal slip velocity at rest
  low_speed_damping_lat: 20000.0 # N s/m per tire, damping of the lateral slip velocity at rest
  rolling_resistance: 0.008      # -, rolling resistance coefficient f_rr (moment f_rr Fz R_eff on the wheel)
  rolling_resistance_speed: 0.02 # m/s, the moment is f_rr Fz R_eff tanh(omega R_eff / this): Coulomb-like

  # --- load transfer ---
  load_transfer_time_constant: 0.1  # s, first-order lag of the accelerations feeding the transfer (suspension)

  # --- Pacejka magic formula (pure slip) ---
  mf_lateral_shape: 1.3          # -, C_y
  mf_lateral_curvature: -1.0     # -, E_y (< 1); -1 puts the force peak near the Fiala sliding angle
  mf_stiffness_peak_load: 2.0    # -, load (x nominal) at which the cornering stiffness peaks (degressive below)
  mf_mu_load_sensitivity: 0.1    # -, mu(Fz) = mu (1 - k (Fz - Fz0)/Fz0)
  mf_longitudinal_stiffness: 12.0  # 1/slip, longitudinal slip stiffness / Fz (C_kappa = k Fz)
  mf_longitudinal_shape: 1.65    # -, C_x
  mf_longitudinal_curvature: 0.0 # -, E_x (< 1)
  # --- combined slip weighting G = cos(atan(B s)) ---
  mf_combined_lateral: 6.0       # -, B_y,kappa: lateral force loss per longitudinal slip
  mf_combined_longitudinal: 8.0  # 1/rad, B_x,alpha: longitudinal force loss per slip angle

  # --- measurement noise (zero-mean Gaussian, standard deviations) ---
  # Paper Table 3 'State noise variance' M_e = [0, 0.075, 0.022, 0.022, 0.009] for [s, d, e_psi, beta, r],
  # used here as standard deviations of the plant's published quantities: s, d come from the position
  # (x and y each 0.075 m, so d and s both see 0.075 m; the paper's s noise 0 is not kept), e_psi from
  # the heading psi, beta and r directly. Speed, wheel-angle and wheel-speed noise are not in the paper.
  measurement_noise: true        # add the noise below in TruthPlant.measure()
  noise_position: 0.075          # m, x and y each
  noise_heading: 0.022           # rad, psi
  noise_sideslip: 0.022          # rad, beta
  noise_yaw_rate: 0.009          # rad/s, r
  noise_speed: 0.02              # m/s, signed speed v
  noise_wheel_angle: 0.002       # rad, steering-angle feedback of each wheel
  noise_wheel_speed: 0.05        # rad/s, wheel spin omega of each wheel
