# Hovering ascent, then the end-mass released at the shortest length that lands directly through
# Mars's atmosphere (J2 on, beta = 100 kg/m^2): shortest_release_to_surface_km of the run.
/**:
  ros__parameters:
    scenario: probe-landing
    configuration: hovering
    m1_kg: 100.0
    m2_kg: 10.0
    l1_m: 10000.0
    reel_start_m: 10.0
    reel_target_m: 1406397.0
    reel_speed_mps: 0.5
    ramp_time_s: 200.0
    theta1_rad: 0.1
    theta2_rad: -0.1
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.0016666666666666668  # a sample every 10 min of sim time
    control_rate_hz: 0.0016666666666666668
    on_slack: continue
    release_length_m: 1406397.0          # l2 at release: the shortest that lands, to 1 m
    probe_release_velocity: rotating_rest   # paper eq. (36); 'tether' for the actual state
    probe_model: circular                   # the paper's; 'elliptic' as an option
    entry_interface_altitude_m: 125000.0
    probe_max_time_s: 172800.0
    mars_atmosphere: exponential
    mars_j2: 1.96045e-3
    probe_ballistic_coefficient_kg_per_m2: 100.0
