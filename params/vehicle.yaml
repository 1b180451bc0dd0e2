# The vehicle: the paper's octo-quad ("Naviator"), 4 arms with two coaxial counter-rotating
# rotors each. Every constant is declared once, here, with unit and bounds; code reads it from
# here, through a vehicle file (vehicles/: these values, a file's own, and its rotor table; the
# naviator's is vehicles/naviator.yaml). Groups are for reading only: names are unique across the file (and across world.yaml).
#
# Frames: body FRD (x forward, y right, z down), origin at the centre of gravity; world NED.
# `source` is "Table I" for the paper's values (verbatim) and "assumption" where the paper is
# silent; `doc` then gives the one-line reason for the choice.

table_i:
  mass_kg:              {value: 2.00,     unit: kg,        min: 0.1,  max: 50.0,   source: Table I, doc: "m, total mass"}
  iyy_kg_m2:            {value: 3.46e-2,  unit: kg m^2,    min: 1.0e-4, max: 10.0, source: Table I, doc: "I_yy, pitch inertia (I_xx = I_yy by symmetry)"}
  k_t_m4:               {value: 1.34e-5,  unit: m^4/rad^2, min: 1.0e-7, max: 1.0e-3, source: Table I, doc: "K_T in T = K_T rho omega^2 (N)"}
  arm_length_m:         {value: 0.3,      unit: m,         min: 0.05, max: 2.0,    source: Table I, doc: "d, centroid to rotor axis in the body xy-plane"}
  drag_coefficient:     {value: 0.8,      unit: "1",       min: 0.0,  max: 5.0,    source: Table I, doc: "C_d of the body, used with area_m2 in -1/2 rho C_d A |v| v"}
  area_m2:              {value: 6.16e-2,  unit: m^2,       min: 1.0e-4, max: 2.0,  source: Table I, doc: "A, rotor disk area (11 inch); also the paper's drag area"}
  kp1:                  {value: 1.50,     unit: "1",       min: -100.0, max: 100.0, source: Table I, doc: "K_P1, pitch PD proportional gain (the paper's controller)"}
  kd1:                  {value: -1.70,    unit: "1",       min: -100.0, max: 100.0, source: Table I, doc: "K_D1, pitch PD derivative gain (negative: multiplies the measured rate)"}
  kp2:                  {value: 1.00,     unit: "1",       min: -100.0, max: 100.0, source: Table I, doc: "K_P2, second PD pair, proportional"}
  kd2:                  {value: -0.84,    unit: "1",       min: -100.0, max: 100.0, source: Table I, doc: "K_D2, second PD pair, derivative"}
  rho_air_kg_m3:        {value: 1.225,    unit: kg/m^3,    min: 0.5,  max: 1.5,    source: Table I, doc: "rho_air"}
  rho_water_kg_m3:      {value: 999.97,   unit: kg/m^3,    min: 990.0, max: 1050.0, source: Table I, doc: "rho_water (fresh water; 1025 for sea water)"}
  g_air_m_s2:           {value: 9.81,     unit: m/s^2,     min: 9.7,  max: 9.9,    source: Table I, doc: "g, gravity"}
  g_water_m_s2:         {value: 0.35,     unit: m/s^2,     min: -3.0, max: 9.81,   source: Table I, doc: "(weight - buoyancy)/m fully submerged: sets the hull's displaced volume (1.93 L); negative floats"}
  omega_max_air_rad_s:  {value: 773.1,    unit: rad/s,     min: 10.0, max: 5000.0, source: Table I, doc: "rotor speed limit in air; actuator command 1.0 means this speed"}
  omega_max_water_rad_s: {value: 23.25,   unit: rad/s,     min: 1.0,  max: 500.0,  source: Table I, doc: "rotor speed limit in water: an operating limit the autopilot enforces"}

geometry:
  ixx_kg_m2:            {value: 3.46e-2,  unit: kg m^2,    min: 1.0e-4, max: 10.0, source: assumption, doc: "equal to I_yy: the frame is symmetric under a 90 degree turn"}
  izz_kg_m2:            {value: 6.0e-2,   unit: kg m^2,    min: 1.0e-4, max: 10.0, source: assumption, doc: "not in Table I; mass sits in the arm plane, so about 1.7 I_xx (less than 2 I_xx: the column is tall)"}
  column_gap_m:         {value: 0.18,     unit: m,         min: 0.02, max: 1.0,    source: assumption, doc: "upper-to-lower rotor distance on an arm; > 2 surface bands so one layer is clear while the other crosses"}
  arm_z_m:              {value: 0.0,      unit: m,         min: -0.5, max: 0.5,    source: assumption, doc: "height of the arm plane below the CG (FRD z); rotors sit at arm_z -/+ gap/2"}
  rotor_radius_m:       {value: 0.14,     unit: m,         min: 0.01, max: 1.0,    source: assumption, doc: "sqrt(A/pi): the 11 inch disk of Table I"}
  leg_foot_radius_m:    {value: 0.20,     unit: m,         min: 0.02, max: 1.0,    source: assumption, doc: "feet sit under the arms at this distance from the column axis"}
  leg_foot_z_m:         {value: 0.23,     unit: m,         min: 0.0,  max: 1.0,    source: assumption, doc: "feet this far below the CG: standing on the pad, the lower rotors are 0.14 m clear of the surface"}

hull:
  hull_column_radius_m: {value: 0.040,    unit: m,         min: 0.005, max: 0.5,   source: assumption, doc: "central pressure vessel (vertical cylinder) holding the electronics"}
  hull_column_top_m:    {value: -0.17,    unit: m,         min: -1.0, max: 0.0,    source: assumption, doc: "FRD z of the column top; the column extends higher than low so the centre of buoyancy sits above the CG (righting moment)"}
  hull_column_bottom_m: {value: 0.13,     unit: m,         min: 0.0,  max: 1.0,    source: assumption, doc: "FRD z of the column bottom"}
  hull_column_slices:   {value: 8,        unit: "1",       min: 1,    max: 64,     source: assumption, doc: "elements along the column for buoyancy by immersion (more: smoother partial immersion)"}
  hull_arm_radius_m:    {value: 0.010,    unit: m,         min: 0.001, max: 0.2,   source: assumption, doc: "arm tube radius; arms run from the column to each rotor axis in the arm plane"}
  hull_pod_radius_m:    {value: 0.014,    unit: m,         min: 0.001, max: 0.2,   source: assumption, doc: "motor pod (vertical cylinder at each arm tip, spanning the column gap)"}
  hull_meniscus_m:      {value: 0.02,     unit: m,         min: 0.001, max: 0.2,   source: assumption, doc: "least half-height over which a hull element goes from dry to wet (meniscus, ripple): keeps buoyancy smooth for the integrator"}

hydrodynamics:
  added_mass_x:         {value: 0.8,      unit: "1",       min: 0.0,  max: 5.0,    source: assumption, doc: "body-x added mass as a fraction of the displaced water mass (vertical column broadside: near 1)"}
  added_mass_y:         {value: 0.8,      unit: "1",       min: 0.0,  max: 5.0,    source: assumption, doc: "body-y added mass fraction, as x by symmetry"}
  added_mass_z:         {value: 0.5,      unit: "1",       min: 0.0,  max: 5.0,    source: assumption, doc: "body-z added mass fraction (column end-on, arms and disks broadside)"}
  added_inertia:        {value: 0.2,      unit: "1",       min: 0.0,  max: 5.0,    source: assumption, doc: "added rotational inertia in water as a fraction of the body inertia, each axis"}
  ang_damp_air_nms:     {value: 0.002,    unit: N m s/rad, min: 0.0,  max: 10.0,   source: assumption, doc: "linear angular damping in air (rotor and body drag), each axis"}
  ang_damp_water_nms:   {value: 0.05,     unit: N m s/rad, min: 0.0,  max: 100.0,  source: assumption, doc: "linear angular damping in water, added by immersion"}
  ang_drag_water_m5:    {value: 5.0e-4,   unit: m^5,       min: 0.0,  max: 1.0,    source: assumption, doc: "quadratic angular drag in water, torque = -k rho |w| w per axis: arms and disks swept broadside"}
  surface_band_m:       {value: 0.06,     unit: m,         min: 0.005, max: 0.5,   source: assumption, doc: "half-width of the band where a rotor is partly submerged: density blends smoothly across it"}
  ventilation_loss:     {value: 0.5,      unit: "1",       min: 0.0,  max: 1.0,    source: assumption, doc: "fraction of thrust lost at the middle of the band (air drawn into the disk)"}
  ventilation_unsteady: {value: 0.3,      unit: "1",       min: 0.0,  max: 1.0,    source: assumption, doc: "amplitude of the unsteady thrust in the band, as a fraction of the band thrust"}
  ventilation_hz:       {value: 9.0,      unit: Hz,        min: 0.1,  max: 100.0,  source: assumption, doc: "main frequency of the unsteady band thrust (slug shedding); a deterministic multi-tone signal"}

propulsion:
  k_q_m5:               {value: 2.0e-7,   unit: m^5/rad^2, min: 1.0e-10, max: 1.0e-4, source: assumption, doc: "K_Q in Q = K_Q rho omega^2; K_Q/K_T = 0.015 m, typical of an 11 inch propeller"}
  rotor_inertia_kg_m2:  {value: 6.0e-5,   unit: kg m^2,    min: 1.0e-7, max: 1.0e-2, source: assumption, doc: "propeller plus motor bell about the spin axis (11 inch, about 15 g blade)"}
  motor_ke_v_s_rad:     {value: 0.015,    unit: V s/rad,   min: 1.0e-4, max: 1.0,  source: assumption, doc: "back-EMF constant = torque constant in N m/A (about 640 rpm/V): full air speed needs 11.6 V of a 4S pack"}
  motor_resistance_ohm: {value: 0.10,     unit: ohm,       min: 0.001, max: 10.0,  source: assumption, doc: "winding plus ESC resistance"}
  motor_current_max_a:  {value: 25.0,     unit: A,         min: 0.1,  max: 500.0,  source: assumption, doc: "ESC current limit (both directions: active braking); sets the spike a wet rotor at air speed draws"}
  esc_kp:               {value: 1.0e-3,   unit: 1/(rad/s), min: 0.0,  max: 1.0,    source: assumption, doc: "ESC speed governor: duty per rad/s of speed error"}
  esc_ki:               {value: 2.0e-2,   unit: 1/rad,     min: 0.0,  max: 10.0,   source: assumption, doc: "ESC speed governor integral gain (duty per rad of accumulated error): removes the load droop; its wind-up in water is what over-speeds a rotor leaving the water"}

battery:
  battery_cells:        {value: 4,        unit: "1",       min: 1,    max: 14,     source: assumption, doc: "LiPo cells in series (4S)"}
  battery_capacity_mah: {value: 3000.0,   unit: mAh,       min: 10.0, max: 100000.0, source: assumption, doc: "capacity: about 20 minutes of hover"}
  battery_resistance_ohm: {value: 0.020,  unit: ohm,       min: 0.0,  max: 2.0,    source: assumption, doc: "pack internal resistance: about 1 V of sag at full thrust"}
  battery_empty_slope_v: {value: 10.0,    unit: V,         min: 0.0,  max: 100.0,  source: assumption, doc: "cell voltage lost per unit of charge drawn past empty (soc < 0): the knee of a spent LiPo"}
  battery_soc_initial:  {value: 1.0,      unit: "1",       min: 0.0,  max: 1.0,    source: assumption, doc: "state of charge at start"}
  avionics_current_a:   {value: 0.5,      unit: A,         min: 0.0,  max: 20.0,   source: assumption, doc: "constant draw of flight controller, radio and sensors"}

sensors:
  imu_gyro_noise_rad_s_rthz: {value: 1.87e-4, unit: rad/s/sqrt(Hz), min: 0.0, max: 0.1, source: assumption, doc: "gyro white noise density, a typical MEMS IMU"}
  imu_gyro_bias_walk_rad_s2_rthz: {value: 3.9e-5, unit: rad/s^2/sqrt(Hz), min: 0.0, max: 0.1, source: assumption, doc: "gyro bias random walk"}
  imu_gyro_bias_init_rad_s: {value: 3.0e-3, unit: rad/s, min: 0.0, max: 0.5, source: assumption, doc: "1-sigma turn-on gyro bias, drawn once from the seed"}
  imu_accel_noise_m_s2_rthz: {value: 1.86e-3, unit: m/s^2/sqrt(Hz), min: 0.0, max: 1.0, source: assumption, doc: "accelerometer white noise density"}
  imu_accel_bias_walk_m_s3_rthz: {value: 6.0e-4, unit: m/s^3/sqrt(Hz), min: 0.0, max: 1.0, source: assumption, doc: "accelerometer bias random walk"}
  imu_accel_bias_init_m_s2: {value: 0.03, unit: m/s^2,   min: 0.0,  max: 2.0,    source: assumption, doc: "1-sigma turn-on accelerometer bias"}
  mag_noise_gauss:      {value: 3.0e-3,   unit: gauss,     min: 0.0,  max: 0.5,    source: assumption, doc: "magnetometer white noise, 1-sigma per sample"}
  baro_noise_hpa:       {value: 0.012,    unit: hPa,       min: 0.0,  max: 5.0,    source: assumption, doc: "absolute pressure white noise, 1-sigma (about 10 cm of air, 0.1 mm of water)"}
  baro_x_m:             {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "pressure sensor position, body FRD x"}
  baro_y_m:             {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "pressure sensor position, body FRD y"}
  baro_z_m:             {value: -0.05,    unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "pressure sensor position, body FRD z (in the column, above the CG)"}
  gps_rate_hz:          {value: 10.0,     unit: Hz,        min: 1.0,  max: 50.0,   source: assumption, doc: "HIL_GPS rate"}
  gps_antenna_z_m:      {value: -0.17,    unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "GPS antenna on the column top, body FRD z; no fix while it is under water"}
  gps_pos_noise_m:      {value: 0.3,      unit: m,         min: 0.0,  max: 20.0,   source: assumption, doc: "horizontal position error, 1-sigma, first-order Gauss-Markov"}
  gps_alt_noise_m:      {value: 0.5,      unit: m,         min: 0.0,  max: 20.0,   source: assumption, doc: "vertical position error, 1-sigma, Gauss-Markov"}
  gps_noise_tau_s:      {value: 20.0,     unit: s,         min: 0.1,  max: 3600.0, source: assumption, doc: "correlation time of the position error"}
  gps_vel_noise_m_s:    {value: 0.05,     unit: m/s,       min: 0.0,  max: 5.0,    source: assumption, doc: "velocity white noise, 1-sigma per axis"}
  gps_reacquire_s:      {value: 2.0,      unit: s,         min: 0.0,  max: 120.0,  source: assumption, doc: "time to a new fix after the antenna leaves the water (hot start)"}
  gps_glitch_s:         {value: -1.0,     unit: s,         min: -1.0, max: 1.0e6,  source: assumption, doc: "fault injection (ArduPilot's SIM_GPS_GLITCH): from this sim time on the GPS position is off by gps_glitch_n_m, gps_glitch_e_m; -1 never"}
  gps_glitch_n_m:       {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "the glitch's north offset"}
  gps_glitch_e_m:       {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "the glitch's east offset"}
  gps_satellites:       {value: 12,       unit: "1",       min: 0,    max: 40,     source: assumption, doc: "satellites reported with a fix"}
  esc_telemetry_hz:     {value: 100.0,    unit: Hz,        min: 1.0,  max: 1000.0, source: assumption, doc: "rate of the ESC telemetry array (rotor speed, current, voltage); capped at the frame rate"}
  battery_telemetry_hz: {value: 10.0,     unit: Hz,        min: 0.1,  max: 100.0,  source: assumption, doc: "BATTERY_STATUS rate"}

# Underwater navigation aids (sim.dvl, sim.acoustic), off by default: with both off nothing is
# drawn from their noise streams and nothing is sent, so the default flight is unchanged.
underwater_nav:
  dvl_enabled:          {value: 0,        unit: "1",       min: 0,    max: 1,      source: assumption, doc: "1: a DVL (a Water Linked A50's figures) sends ODOMETRY and DISTANCE_SENSOR while bottom-locked; 0: none"}
  dvl_x_m:              {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "DVL position, body FRD x"}
  dvl_y_m:              {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "DVL position, body FRD y"}
  dvl_z_m:              {value: 0.13,     unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "DVL position, body FRD z: under the column bottom, 0.10 m above the feet"}
  dvl_roll_deg:         {value: 0.0,      unit: deg,       min: -180.0, max: 180.0, source: assumption, doc: "DVL mounting roll: the sensor frame (X forward, Z along its axis) from body FRD, 3-2-1; all 0 looks down"}
  dvl_pitch_deg:        {value: 30.0,     unit: deg,       min: -90.0, max: 90.0,  source: assumption, doc: "DVL mounting pitch, the sensor axis tilted towards the nose (0: straight down). The naviator cruises nose down at CRUISE_PITCH_DEG (70 deg): looking straight down the DVL loses lock past 42 deg of pitch, the whole cruise. At 30 deg its 22.5 deg beams (each lost beyond dvl_max_incidence_deg from the floor's normal) keep all four over a flat floor from 12 deg nose up to 72 deg nose down: the level hold with its nose-up swing of up to 10 deg as the cruise rotation starts, and the cruise, each with 2 deg to spare (at 35 the swing loses lock)"}
  dvl_yaw_deg:          {value: 0.0,      unit: deg,       min: -180.0, max: 180.0, source: assumption, doc: "DVL mounting yaw"}
  dvl_beam_angle_deg:   {value: 22.5,     unit: deg,       min: 5.0,  max: 45.0,   source: assumption, doc: "each of the 4 beams' angle off the sensor axis, Janus X (the A50's 22.5)"}
  dvl_range_min_m:      {value: 0.05,     unit: m,         min: 0.0,  max: 10.0,   source: assumption, doc: "shortest beam range (times cos of the beam angle: a level sensor's altitude) that locks (the A50's 0.05 m)"}
  dvl_range_max_m:      {value: 50.0,     unit: m,         min: 0.1,  max: 6000.0, source: assumption, doc: "longest beam range, counted as dvl_range_min_m (the A50's 50 m)"}
  dvl_max_incidence_deg: {value: 60.0,    unit: deg,       min: 1.0,  max: 89.0,   source: assumption, doc: "a beam meeting the floor further than this from its normal returns nothing (grazing incidence)"}
  dvl_noise_m_s:        {value: 0.01,     unit: m/s,       min: 0.0,  max: 1.0,    source: assumption, doc: "per-beam velocity noise, 1-sigma (simulators use 0.005-0.026): about 1.8 cm/s horizontal and 0.5 cm/s vertical over 4 beams, the A50's typical figure of merit"}
  dvl_scale_error:      {value: 0.001,    unit: "1",       min: -0.1, max: 0.1,    source: assumption, doc: "fractional error of every beam's velocity (sound speed, transducer geometry): the A50's 0.1 % long-term accuracy"}
  dvl_range_noise_m:    {value: 0.02,     unit: m,         min: 0.0,  max: 5.0,    source: assumption, doc: "per-beam range noise, 1-sigma, in the reported altitude"}
  dvl_dropout_prob:     {value: 0.02,     unit: "1",       min: 0.0,  max: 1.0,    source: assumption, doc: "chance a bottom-locked ping is still invalid (lost returns): no report"}
  dvl_latency_s:        {value: 0.03,     unit: s,         min: 0.0,  max: 2.0,    source: assumption, doc: "from the ping's centre (when its velocity is valid) to the report being sent: processing (no vendor figure found)"}
  usbl_enabled:         {value: 0,        unit: "1",       min: 0,    max: 1,      source: assumption, doc: "1: an acoustic position fix (USBL, a Water Linked UGPS's kind) sends GPS_INPUT while the transponder is under water; 0: none"}
  usbl_x_m:             {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "transponder position, body FRD x"}
  usbl_y_m:             {value: 0.0,      unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "transponder position, body FRD y"}
  usbl_z_m:             {value: -0.17,    unit: m,         min: -1.0, max: 1.0,    source: assumption, doc: "transponder position, body FRD z: on the column top, facing the base above"}
  usbl_rate_hz:         {value: 2.0,      unit: Hz,        min: 0.1,  max: 10.0,   source: assumption, doc: "fix rate (1-4 Hz for such systems; slower than the DVL)"}
  usbl_latency_s:       {value: 0.3,      unit: s,         min: 0.0,  max: 5.0,    source: assumption, doc: "a fix is sent this long after the moment it is of (no vendor figure found)"}
  usbl_noise_min_m:     {value: 0.2,      unit: m,         min: 0.0,  max: 50.0,   source: assumption, doc: "least horizontal position noise, 1-sigma per axis"}
  usbl_noise_range_frac: {value: 0.01,    unit: "1",       min: 0.0,  max: 0.2,    source: assumption, doc: "horizontal position noise per metre of slant range, 1-sigma per axis, when above usbl_noise_min_m"}
  usbl_bearing_noise_deg: {value: 1.5,    unit: deg,       min: 0.0,  max: 20.0,   source: assumption, doc: "bearing error, 1-sigma, white (a USBL at 110 m showed about 2 deg)"}
  usbl_outlier_prob:    {value: 0.02,     unit: "1",       min: 0.0,  max: 1.0,    source: assumption, doc: "chance a fix is an outlier (multipath), its stated accuracy unchanged"}
  usbl_outlier_m:       {value: 5.0,      unit: m,         min: 0.0,  max: 500.0,  source: assumption, doc: "an outlier's extra horizontal error, in a uniform direction"}

# Open-circuit voltage of one LiPo cell (V) at state of charge 0, 0.1, ..., 1.0: a typical
# discharge curve (source: assumption).
battery_ocv_cell_v: [3.27, 3.61, 3.69, 3.71, 3.73, 3.77, 3.80, 3.84, 3.92, 4.03, 4.20]
