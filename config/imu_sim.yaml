# Parameters of the imu_sim node (sim_node/imu_sim_node.py), with their defaults.
# One definition of every option: insalign_ros/options/sim.py (OPTIONS); the names are
# the `insalign sim` flags in snake_case, with the unit in the name. Angles follow the
# aerospace convention (FRD body in NED), heading clockwise from true north.
# Run: imu_sim --ros-args --params-file config/imu_sim.yaml
# (read-only) parameters are fixed at start-up; the others can change while it runs.
imu_sim:
  ros__parameters:
    # length of the simulated record (node: 0 = forever) [s] (read-only)
    duration_s: 0.0
    # IMU sample rate [Hz]
    rate_hz: 100.0
    # stamp of the first sample, seconds since the Unix epoch (node: with publish_clock) [s]
    # (read-only)
    start_time_s: 1700000000.0
    # true roll, right side down positive [deg]
    roll_deg: 0.0
    # true pitch, nose up positive [deg]
    pitch_deg: 0.0
    # true heading of the body x axis, clockwise from true north [deg]
    heading_deg: 0.0
    # geodetic latitude, north positive [deg]
    latitude_deg: 45.0
    # longitude, east positive [deg]
    longitude_deg: 0.0
    # height above the WGS-84 ellipsoid [m]
    height_m: 0.0
    # sensor grade: mems, navigation, paper, tactical (read-only)
    grade: paper
    # a real part instead of the grade: adis16405, adis16470, hg4930, rlg-nav, stim300,
    # xsens-dot (offsets, scale errors, warm-up, engine lines, LSB steps, time-tag jitter)
    # (read-only); empty = the grade
    preset: ''
    # seed of the random errors (same seed, same data) (read-only)
    seed: 0
    # accelerometer turn-on bias, 1-sigma per axis [ug] (read-only); unset = the grade's figure
    # accel_bias_ug: 0.0
    # velocity random walk [m/s/sqrt(h)] (read-only); unset = the grade's figure
    # accel_vrw_mps_sqrth: 0.0
    # gyro turn-on bias, 1-sigma per axis [deg/h] (read-only); unset = the grade's figure
    # gyro_bias_dph: 0.0
    # angle random walk [deg/sqrt(h)] (read-only); unset = the grade's figure
    # gyro_arw_dpsh: 0.0
    # accelerometer Gauss-Markov bias instability, steady-state 1-sigma [ug] (read-only); unset
    # = the grade's figure
    # accel_bias_instability_ug: 0.0
    # gyro Gauss-Markov bias instability, steady-state 1-sigma [deg/h] (read-only); unset = the
    # grade's figure
    # gyro_bias_instability_dph: 0.0
    # correlation time of the Gauss-Markov biases [s] (read-only); unset = the grade's figure
    # bias_correlation_time_s: 0.0
    # wave/wind sway amplitude in roll [deg]
    sway_roll_deg: 0.0
    # wave/wind sway amplitude in pitch [deg]
    sway_pitch_deg: 0.0
    # wave/wind sway amplitude in heading [deg]
    sway_heading_deg: 0.0
    # sway frequency [Hz]
    sway_hz: 0.1
    # engine vibration frequency [Hz]
    vibration_hz: 25.0
    # sinusoidal engine vibration amplitude of specific force, every axis [m/s^2]
    vibration_accel_mps2: 0.0
    # sinusoidal engine vibration amplitude of attitude, every axis [deg]
    vibration_angular_deg: 0.0
    # random engine vibration of specific force, 1-sigma per sample [m/s^2]
    vibration_accel_random_mps2: 0.0
    # random engine vibration of angular rate, 1-sigma per sample [deg/s]
    vibration_gyro_random_dps: 0.0
    # motion scenario: a YAML file (*.yaml, a list of segments), or segments
    # "kind,at=S,duration_s=S,name=value;..." with kinds rest, knock (accel_mps2, yaw_deg,
    # axis), turn (angle_deg), drive (accel_mps2, turn_deg), shake (accel_mps2, accel_hz, axis,
    # yaw_deg, yaw_hz); empty = at rest
    motion: ''
    # header.frame_id of the IMU messages (FLU)
    frame_id: imu_link
    # simulated seconds per wall-clock second (1 = real time)
    time_scale: 1.0
    # publish rosgraph_msgs/Clock on /clock; stamps then run from start_time_s (read-only)
    publish_clock: false
    # publish the ground truth on imu/truth/* (read-only)
    publish_truth: true
