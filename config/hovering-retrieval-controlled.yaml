# Hovering elevator, end-mass reeled in from 250 km with feedback damping (libration_damping).
# Issue 13: the libration_damping law (core/control/libration_damping.py, docs/model.md) damps the
# swing that the constant-speed retrieval of hovering-descent winds up until slack at 13.85 km.
/**:
  ros__parameters:
    scenario: hovering-retrieval-controlled
    configuration: hovering
    m1_kg: 100.0
    m2_kg: 10.0
    l1_m: 10000.0
    reel_start_m: 250000.0
    reel_target_m: 10.0       # l0
    reel_speed_mps: 5.0       # cap of the nominal speed (max_reel_speed_mps: 10)
    ramp_time_s: 200.0        # the acceleration limit pi V / (2 t_v) = 0.039 m/s^2
    hold_time_s: 3600.0       # an hour at l0 after arrival, to see the swing left
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.016666666666666666   # a sample and a reel command a minute
    control_rate_hz: 0.016666666666666666
    on_slack: stop
    reel_law: libration_damping
    damping_gain: 2.0         # kappa: reel rate per transverse speed of the end-mass
    lean_angle_rad: 0.05      # Coriolis lean allowed by the nominal speed
    reel_rate_per_s: 0.0002   # lambda: |l'| <= lambda |l - l0| + end_speed_mps
    end_speed_mps: 0.01
    pull_fraction: 0.5
    max_duration_s: 259200.0  # 3 days: the target; not there by then ends with time_limit
