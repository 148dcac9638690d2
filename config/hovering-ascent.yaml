# Hovering elevator, end-mass reeled out from the station towards Mars (paper section 5.3, Fig. 5).
/**:
  ros__parameters:
    scenario: hovering-ascent
    configuration: hovering
    m1_kg: 100.0            # station
    m2_kg: 10.0             # end-mass
    l1_m: 10000.0           # station height above the anchor
    reel_start_m: 10.0      # l0
    reel_target_m: 1500000.0
    reel_speed_mps: 0.5
    ramp_time_s: 200.0
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.0016666666666666668  # a sample every 10 min of sim time
    control_rate_hz: 0.0016666666666666668
    # The paper's start ramp asks the end-mass for pi V / (2 t_v) = 3.9 mm/s^2 away from the
    # station, more than the 2.2 mm/s^2 of net pull there: segment 2 is slack for about the
    # first two minutes (see docs/validation.md). Record it and go on, as the paper does.
    on_slack: continue
