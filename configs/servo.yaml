# Gains of the classical visual-servo hunter (agents/servo.py), their one source: ServoGains has no defaults and
# VisualServoAgent reads this file when given no gains. docs/servo.md explains each.
ibvs_gain: 8.0            # lambda (1/s): image error -> body velocity, v = lambda Z e
max_body_speed: 0.65      # m/s, cap on the commanded body velocity
body_velocity_gain: 25.0  # 1/s, the body's velocity loop (qdd = K_v (qd* - qd))
heave_kp: 60.0            # 1/s^2, depth PD towards the top of the depth band
heave_kd: 15.0            # 1/s
joint_kp: 120.0           # 1/s^2, jaw and tongue PD (critically damped with joint_kd)
joint_kd: 22.0            # 1/s
depth_margin: 0.004       # m below the top of the depth band
strike_tolerance: 0.008   # m, predicted lateral miss allowed at the tip's arrival
strike_overshoot: 0.015   # m, the tongue aims this far past the insect
tongue_accel: 80.0        # m/s^2, the tongue's acceleration at full force (interception timing)
retarget_ratio: 0.7       # switch target only to one nearer than this fraction of the current (hysteresis)
track_gate: 0.04          # m, association gate (plus 3 sigma of the track)
track_accel_noise: 0.5    # m/s^2, the Kalman filter's process noise
max_misses: 5             # frames a track survives without a measurement
imm_accel_noise: 0.3      # m/s^2, tracker="imm" (agents.tracking.IMMTracker): the quiet model's process noise
imm_maneuver_noise: 2.0   # m/s^2, tracker="imm": the maneuvering model's
imm_stay: 0.98            # tracker="imm": per-frame probability that a track keeps its model
sweep_spacing: 1.4        # search="sweep": its lanes at most this many sight ranges apart (EyeParams.sight_range)
screen_height: 0.015      # m above the water, screen="height": the lowest a huntable track may be (insects fly at
                          # >= 0.03 m, floating debris lies at 0.002 m: halfway, on training seeds)
