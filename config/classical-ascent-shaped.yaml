# Classical elevator, climber ascent whose speed damps the tether's swing (libration_damping).
# Issue 13, paper section 4.1's ascent: the libration_damping law adds to the nominal
# 0.5 m/s kappa times the station's transverse speed about the anchor, so the climber's
# Coriolis force takes the swing out; the three-phase law arrives with its 0.1 rad intact.
/**:
  ros__parameters:
    scenario: classical-ascent-shaped
    configuration: classical
    m1_kg: 10.0             # climber
    m2_kg: 100.0            # station at the end of the tether
    total_length_m: 100000.0
    reel_start_m: 10.0
    reel_target_m: 99990.0
    reel_speed_mps: 0.5
    ramp_time_s: 25.0       # the acceleration limit pi V / (2 t_v) = 0.031 m/s^2
    theta1_rad: 0.1
    theta2_rad: -0.1
    theta1_rate_radps: 0.0
    theta2_rate_radps: 0.0
    initial_true_anomaly_rad: 0.0
    telemetry_rate_hz: 0.016666666666666666
    control_rate_hz: 0.016666666666666666
    reel_law: libration_damping
    damping_gain: 1.0       # kappa: climber speed per transverse speed of the station
    reel_rate_per_s: 0.001  # braking over the last 500 m
    end_speed_mps: 0.01
    max_duration_s: 259200.0
