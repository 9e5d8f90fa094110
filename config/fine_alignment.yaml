# Parameters of the fine_alignment node (insalign_ros/fine_alignment_node.py), with their
# defaults. The aligner options are those of `insalign align` in snake_case (one definition:
# insalign_ros/align_config.py OPTIONS), the unit in the name; then the node's own
# (insalign_ros/node_params.py NODE_OPTIONS). Angles follow the aerospace convention (FRD body
# in NED): heading clockwise from TRUE north. Defaults are the paper's (Table 1, eq. 33-36).
# Run: fine_alignment --ros-args --params-file config/fine_alignment.yaml -p latitude_deg:=45.0
# A change of an aligner option at run time restarts the alignment (logged); (live) node
# options apply at once; (read-only) ones are fixed at start-up.
fine_alignment:
  ros__parameters:
    # geodetic latitude of the IMU (required) [deg] [-90, 90]
    # latitude_deg: 45.0   # REQUIRED: no default; without it the node exits with an error
    # longitude, east positive [deg] [-180, 180]
    longitude_deg: 0.0
    # height above the WGS-84 ellipsoid [m] (-10000, 100000)
    height_m: 0.0
    # Kalman filter period (the INS runs at the IMU rate) [s] (0, 60]
    filter_period_s: 1.0
    # take every noise figure below from a sensor grade (mems, navigation, paper, tactical); empty
    # = the figures as given
    grade: ''
    # velocity random walk (eq. 33) [m/s/sqrt(h)] [0, 1000000000]
    accel_vrw_mps_sqrth: 0.06
    # angle random walk (eq. 33) [deg/sqrt(h)] [0, 1000000000]
    gyro_arw_dpsh: 0.01
    # initial 1-sigma of the accelerometer bias states (eq. 35: 0.001 m/s^2) [ug] [0, 1000000000]
    accel_bias_sigma_ug: 101.97162129779284
    # initial 1-sigma of the gyro drift states (Table 1) [deg/h] [0, 1000000000]
    gyro_bias_sigma_dph: 0.01
    # zero-velocity measurement 1-sigma (eq. 34) [m/s] (0, 100]
    zupt_sigma_mps: 0.01
    # initial roll/pitch error 1-sigma (eq. 35) [deg] (0, 90]
    initial_tilt_sigma_deg: 1.0
    # initial heading error 1-sigma (eq. 35; coarse alignment may raise it) [deg] (0, 180]
    initial_heading_sigma_deg: 1.0
    # error model of heading references: constant (a fixed unknown offset) or white (independent
    # at every update, the paper's)
    heading_model: 'constant'
    # feed estimated biases back into the IMU data
    bias_feedback: false
    # how fine alignment starts: coarse, given, coarse_with_heading
    initial_attitude: 'coarse'
    # length of the analytic coarse alignment [s] (0, 3600]
    coarse_duration_s: 10.0
    # initial roll (initial_attitude: given) [deg] [-180, 180]
    initial_roll_deg: 0.0
    # initial pitch (initial_attitude: given) [deg] (-90, 90)
    initial_pitch_deg: 0.0
    # initial heading, clockwise from true north (initial_attitude: given, coarse_with_heading)
    # [deg] [-360, 360]
    initial_heading_deg: 0.0
    # ZUPTs with a larger NIS are rejected as motion (chi-square, 3 dof; 0 = never) [0,
    # 1000000000]
    zupt_gate_nis: 30.0
    # roll/pitch 1-sigma below which the attitude counts as aligned [deg] (0, 90]
    aligned_tilt_sigma_deg: 0.5
    # heading 1-sigma below which the heading counts as aligned [deg] (0, 180]
    aligned_heading_sigma_deg: 1.0
    # a stamp gap longer than this restarts the filter intervals [s] (0, 3600]
    max_gap_s: 1.0
    # a stamp this far behind the last one resets the alignment (looping bag) [s] (0, 3600]
    time_jump_back_s: 1.0
    # world frame of imu/data orientations: enu (REP-103) or ned (FRD sensor frame
    # `<frame_id>_ned` w.r.t. NED) (read-only)
    world_frame: 'enu'
    # publish fixed_frame -> IMU frame on /tf at the filter rate (needs tf2_msgs) (live)
    publish_tf: false
    # parent frame of the TF ('' = world_frame: enu or ned) (live)
    fixed_frame: ''
    # record outputs and input to this .mcap file, or to a new file in this directory if it ends
    # with '/' or is one ('' = off) (read-only)
    record_path: ''
    # also record the IMU (and heading) input (read-only)
    record_input: true
    # smallest 1-sigma accepted from the heading topic; smaller ones are raised to it (0 = none)
    # [deg] [0, 180] (live)
    heading_topic_sigma_floor_deg: 0.0
    # IMU rate the input diagnostics expect (0 = estimated from the stamps) [Hz] [0, 100000]
    # (live)
    expected_rate_hz: 0.0
    # events: rclpy's EventsExecutor (about 10x the message rate), single: SingleThreadedExecutor
    # (read-only)
    executor: 'events'
    # input diagnostics turn ERROR after this long without an IMU message (wall time) [s] (0,
    # 3600] (live)
    no_data_timeout_s: 5.0
