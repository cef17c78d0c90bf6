# ride_comfort_ros: the one configuration truth.
#
# The nodes load this file as ROS 2 parameters (`--params-file`, or the launch files);
# the `ride-comfort` command line loads the same file (`--config FILE` takes another one
# of the same form). SI units throughout; speed is in km/h because it is set by people.
#
# The vehicle is the high-speed passenger car of Dumitriu, Table 2. Per-bogie and per-axle
# conventions follow the paper: `secondary_vertical_stiffness` is 2k_zc (one bogie),
# `primary_vertical_stiffness` is 4k_zb (one bogie, both axles), and so on.

/**:
  ros__parameters:
    weighting: en12299            # constant set of W_b and W_d: en12299 (as in the paper) or iso2631
    vehicle_id: ''                # this vehicle's name, in the diagnostics' hardware_id and a bag's provenance ('': none)

track_vehicle_sim:
  ros__parameters:
    # --- carbody (Table 2) ---
    carbody_mass: 34000.0                 # kg, m_c
    carbody_pitch_inertia: 1.96e+6        # kg*m^2, J_c
    carbody_length: 26.4                  # m, L
    bogie_pivot_distance: 19.0            # m, 2a_c
    # Bending stiffness: give bending_frequency (Hz) OR EI (N*m^2), never both.
    # 8.0 Hz is what Table 2's EI = 3.16e9 N*m^2 gives (eq. 3-4).
    bending_frequency: 8.0                # Hz, first symmetric vertical bending mode
    # zeta_mc = c_mc / (2 sqrt(k_mc m_mc)) with c_mc = 53.1 kN*s/m, k_mc = 89.0 MN/m, m_mc = 35.2 t;
    # kept constant when the bending frequency varies (docs/model.md: reproduces Fig. 4-6).
    bending_damping_ratio: 0.0150         # 1, zeta_mc
    # modal_mass (kg, m_mc) is not set: it defaults to rho * integral(X_c^2 dx) = 35.2e3 kg.
    # --- bogie (Table 2) ---
    bogie_mass: 3200.0                    # kg, m_b
    bogie_pitch_inertia: 2050.0           # kg*m^2, J_b
    bogie_wheelbase: 2.56                 # m, 2a_b
    # --- traction rod between carbody and bogie ---
    traction_height_carbody: 1.30         # m, h_c (below the carbody neutral axis)
    traction_height_bogie: 0.20           # m, h_b (above the bogie centre of gravity)
    traction_stiffness: 4.0e+6            # N/m, 2k_xc (one bogie)
    traction_damping: 50000.0             # N*s/m, 2c_xc
    # --- secondary suspension (one bogie) ---
    secondary_vertical_stiffness: 1.2e+6  # N/m, 2k_zc
    secondary_vertical_damping: 34300.0   # N*s/m, 2c_zc  (zeta_zc = 0.12, eq. 48)
    secondary_pitch_stiffness: 256000.0   # N*m/rad, 2k_theta_c
    secondary_pitch_damping: 2000.0       # N*m*s/rad, 2c_theta_c
    # --- primary suspension (one bogie, both axles) ---
    primary_vertical_stiffness: 4.4e+6    # N/m, 4k_zb
    primary_vertical_damping: 52200.0     # N*s/m, 4c_zb  (zeta_zb = 0.22, eq. 48)
    # --- the run ---
    speed_kmh: 250.0                      # km/h
    track_quality: low                    # ORE B176 level: low (A = 1.080e-6 rad*m) or high (4.032e-7)
    seed: 0                               # seed of the track irregularity generator
    duration: 0.0                         # s, 0 = unbounded
    publish_clock: false                  # true: be the graph's clock source (/clock), faster than real time
    rate_factor: 4.0                      # simulated s per wall-clock s with publish_clock (0 = as fast as possible)
    sample_rate: 500.0                    # Hz, simulated IMU sample rate
    # --- the route (off by default: '' is the constant-speed run above) ---
    route: ''                             # '', default (the package's 500-km line) or a GeoJSON LineString file
    route_reversed: false                 # true: from the route's end to its beginning
    # route_start (m along the route) is not set: the run departs from the beginning in its direction
    stops: ''                             # m along the route, e.g. '12000, 31000' ('': none)
    dwell_time: 120.0                     # s standing at each stop
    acceleration: 0.5                     # m/s^2, starting up to speed_kmh (the cruise)
    deceleration: 0.7                     # m/s^2, braking to a stop (service braking)
    rough_sections: ''                    # START_M:END_M:FACTOR on A, e.g. '9000:9300:6' ('': none)
    gnss_rate: 5.0                        # Hz, GNSS fixes on a route (/vehicle/gnss/fix)
    gnss_noise: 1.5                       # m, GNSS error on east and north (3 m on up)
    gnss_correlation_time: 0.0            # s, 0: white from fix to fix

comfort_estimator:
  ros__parameters:
    # relative names resolve in the node's namespace (/veh1/carbody/centre/imu under /veh1);
    # an absolute one (/imu/data) is taken as given. In a bag, relative means under /.
    imu_topics: [carbody/centre/imu, carbody/front/imu, carbody/rear/imu]
    point_names: [centre, front, rear]
    block_duration: 5.0                   # s, EN 12299 rms block
    evaluation_blocks: 60                 # blocks in one evaluation period (60 x 5 s = 5 min)
    stale_timeout: 2.0                    # s of silence on a topic before its status is STALE
    identify_period: 0.0                  # s of data between identifications of the vehicle (0: none;
    #                                       the simulation launch and `run` use 600: their baseline is the simulated car)
    identify_baseline: ''                 # YAML of the nominal vehicle and track ('': the package config)
    # Hz, or auto: the nominal rate is measured from the header stamps (first 10 s) and the
    # weightings are designed for it; a number is the rate the data must have.
    sample_rate: auto
    # Sensor-to-carbody rotation per point (or one for all): auto (roll and pitch from the
    # median specific force of the first 120 s, yaw 0), "auto yaw=DEG", or "ROLL,PITCH,YAW" in deg.
    mounting: [auto]
    # Unit of linear_acceleration: auto (9.81 m/s^2 or 1 g at rest, told apart by the median
    # |specific force|; anything else, or no gravity with mounting auto: no value), m/s2 or g.
    units: auto
    # What times a sample: auto (header.stamp, unless the first 200 stamps are all equal or
    # mostly do not advance: then the bag's log time, live the receive time), header or log.
    stamps: auto
    # Which blocks count (EN 12299 evaluates a running vehicle): auto (the speed rule where
    # the recording has a speed or GNSS topic, else standstills found from the vibration,
    # with a warning), speed (a speed source is required) or all (every block, stops too).
    running: auto
    min_speed_kmh: 10.0                   # km/h: a block counts above it over its whole 5 s
    # The speed source: auto (a TwistStamped or TwistWithCovarianceStamped topic, else
    # nav_msgs/Odometry, chosen by type), none, or a topic; positions: a NavSatFix topic.
    speed_topic: auto
    gnss_topic: auto
    speed_class_kmh: 20.0                 # km/h: width of the speed classes of N_MV
