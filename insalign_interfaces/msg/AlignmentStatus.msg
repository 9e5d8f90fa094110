# State of the static INS fine alignment, published by the fine_alignment node.
#
# Angle conventions (aerospace, NOT REP-103 ENU yaw):
# - attitude of the FRD body frame (x forward, y right, z down) in the local-level NED frame
#   (x north, y east, z down);
# - heading_deg: heading of the body x axis, degrees clockwise from TRUE north, in [0, 360)
#   (REP-103 ENU yaw = 90 deg - heading_deg);
# - pitch_deg: nose up is positive, in [-90, 90];
# - roll_deg: right side down is positive, in (-180, 180].
# Biases are expressed in the body frame of the input sensor_msgs/Imu, i.e. FLU per REP-145.
# Every *_sigma* field is a 1-sigma standard deviation in the unit of the matching value.

# stamp: time of the last processed IMU sample; frame_id: frame_id of the input IMU.
std_msgs/Header header

# Alignment phase.
# No (or not enough) valid IMU data received yet.
uint8 PHASE_WAITING_FOR_DATA=0
# Averaging data for the analytic coarse alignment.
uint8 PHASE_COARSE=1
# Error-state EKF fine alignment running (ZUPT and, if given, heading updates).
uint8 PHASE_FINE=2
# Fine alignment has converged.
uint8 PHASE_ALIGNED=3
# One of the PHASE_* constants above.
uint8 phase

# True once a heading given through ~/set_heading is in use.
bool heading_aided
# False when the gyros cannot resolve Earth rate (e.g. MEMS): the heading is then unknown
# until one is given through ~/set_heading, whatever heading_deg says.
bool heading_observable
# True while the IMU data look stationary (ZUPT applied).
bool stationary
# True while the IMU moves (stationarity detector, or ZUPTs rejected): no ZUPT, the INS
# coasts, the sigmas grow; a move longer than max_motion_s restarts the alignment.
bool moving
# Motion events since start-up, and how long the current one has lasted [s] (0 at rest).
uint32 motion_events
float64 motion_duration_s

# Attitude [deg], conventions above.
float64 roll_deg
float64 pitch_deg
float64 heading_deg
# 1-sigma of roll_deg, pitch_deg and heading_deg [deg].
float64 roll_sigma_deg
float64 pitch_sigma_deg
float64 heading_sigma_deg

# Accelerometer bias estimate and its 1-sigma [m/s^2], input IMU body frame (FLU).
geometry_msgs/Vector3 accel_bias
geometry_msgs/Vector3 accel_bias_sigma
# Gyro bias estimate and its 1-sigma [rad/s], input IMU body frame (FLU).
geometry_msgs/Vector3 gyro_bias
geometry_msgs/Vector3 gyro_bias_sigma

# INS velocity just before the last zero-velocity update, i.e. the velocity error [m/s],
# ENU axes (x east, y north, z up).
geometry_msgs/Vector3 velocity_error

# Theoretical 1-sigma floors for this IMU and latitude [deg]: the heading floor set by the
# gyro bias against the horizontal Earth rate, the tilt floor by the accel bias against g.
float64 heading_floor_deg
float64 tilt_floor_deg

# Normalized innovation squared of the last measurement update, and the dimension of that
# innovation (its expected value for a consistent filter); 0 dof if there was no update yet.
float64 last_nis
uint32 last_nis_dof

# Zero-angular-rate aid (at rest the attitude is constant; parameter zero_rate): whether the
# last update used it, and its measurement noise, the angular disturbance of the body per
# filter interval identified from the data [microrad] (NaN while off or not identified).
bool zero_rate_active
float64 zero_rate_sigma_urad

# Time since fine alignment began [s], IMU time; 0 before.
float64 elapsed_s
# IMU samples used, and samples rejected (non-finite, out of order, stamp gaps...).
uint64 samples_processed
uint64 samples_rejected

# Human-readable state, e.g. "fine alignment: heading sigma 0.21 deg".
string message
