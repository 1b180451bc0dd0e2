# The autopilot's parameters. Names are at most 16 characters: the MAVLink parameter service
# serves these declarations as they are. Vehicle constants (K_T, arm length,
# rotor table, omega limits) are read from vehicle.yaml, declared there once.

allocation:
  ALLOC_OMEGA_MIN:  {value: 0.0,   unit: rad/s, min: 0.0, max: 200.0, source: assumption, doc: "lowest speed the allocator asks of a running rotor (0: rotors may stop)"}
  ALLOC_ITER:       {value: 6,     unit: "1",   min: 1,   max: 20,    source: assumption, doc: "when thrust gives way for roll and pitch, it may move 2^-ALLOC_ITER further toward the middle of its range, as far as yaw needs"}

interface_cut:
  CUT_ENABLE:       {value: 1,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "1: each rotor is cut while it crosses the surface (Section III); 0: never, to measure what the cut is worth"}
  CUT_BAND_M:       {value: 0.08,  unit: m,     min: 0.0, max: 1.0,   source: assumption, doc: "half-width of the cut zone around the surface, measured at the rotor hub (the sim's wetting band is 0.06 m)"}
  CUT_LEAD_S:       {value: 0.08,  unit: s,     min: 0.0, max: 2.0,   source: assumption, doc: "a rotor in the air heading down: the zone grows by this time times its speed (a braking rotor needs about 60 ms to stop); heading away from the surface it shrinks by the same, down to CUT_EXIT_M"}
  CUT_FLOOR:        {value: 0.0,   unit: "1",   min: 0.0, max: 1.0,   source: assumption, doc: "fraction of its limit a cut rotor may still turn at (0: stopped)"}
  CUT_RAMP_S:       {value: 0.15,  unit: s,     min: 0.0, max: 5.0,   source: assumption, doc: "time to ramp a rotor back to full authority once it is clear of the zone"}
  CUT_EXIT_M:       {value: 0.08,  unit: m,     min: 0.0, max: 1.0,   source: assumption, doc: "least half-width of the cut zone of a rotor heading away from the surface: it leaves its zone CUT_LEAD_S x its speed sooner, but not within this (a rotor spun up while still partly wet tilts the vehicle: 0.04 m doubled the breach tilt, 0.06 m added half); at most CUT_BAND_M, so at the default band the zone is the band. A wet rotor rising towards the surface is cut from this margin too: cut from a wider band, the lower layer stopped while the top one was still in its zone, and nothing lifted the vehicle out"}
  CUT_CLEAR_M:      {value: 0.09,  unit: m,     min: 0.0, max: 1.0,   source: assumption, doc: "a rotor rising out of the water stays cut until its hub is this far above the surface by the estimate (at least CUT_EXIT_M): the sim's wetting band is 0.06 m and the height estimate just past a breach, its pressure sensor in air, errs by about 1 cm (1 sigma); at 0.08 m a rotor spun up with its blade tips still wet in some runs (breach tilt to 6.6 deg, its start current counted as a wet rotor's); 0.10 m held the top layer so long that the other one's zone met it (rotor limit ratio 0.998)"}

estimation:
  EST_ATT_KP:       {value: 0.3,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "attitude filter: proportional gain of the accelerometer and magnetometer correction (Mahony)"}
  EST_ATT_KI:       {value: 0.05,  unit: 1/s^2, min: 0.0, max: 5.0,   source: assumption, doc: "attitude filter: gyro-bias integral gain"}
  EST_ACC_GATE:     {value: 0.15,  unit: "1",   min: 0.01, max: 1.0,  source: assumption, doc: "accelerometer correction fades out as |f|/g leaves 1 by this fraction (thrust spikes, bumps)"}
  EST_MAG_KP:       {value: 0.5,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "attitude filter: heading correction gain from the magnetometer"}
  EST_HGT_TAU_S:    {value: 0.3,   unit: s,     min: 0.01, max: 10.0, source: assumption, doc: "height filter: time constant of the pressure correction against the integrated vertical acceleration"}
  EST_POS_TAU_S:    {value: 1.0,   unit: s,     min: 0.05, max: 30.0, source: assumption, doc: "horizontal filter: time constant of the GPS position correction against the integrated acceleration"}
  EST_WET_OMEGA:    {value: 15.0,  unit: rad/s, min: 1.0, max: 200.0, source: assumption, doc: "rotor speed above which its load tells its medium (slower, the current says little)"}
  EST_WET_RHO:      {value: 35.0,  unit: kg/m^3, min: 2.0, max: 900.0, source: assumption, doc: "load-density threshold between air and water: the geometric mean of the two (1.2 and 1000)"}
  EST_WET_CONF:     {value: 0.3,   unit: "1",   min: 0.0, max: 1.0,   source: assumption, doc: "the rotor load tells the medium only where it is at least this share of |motor torque| + |inertia torque| and the current changed by at most this share of its size between two ESC reports (a dry rotor braking or spinning up at the current limit reads as anything)"}
  EST_PROBE_S:      {value: 0.05,  unit: s,     min: 0.0, max: 1.0,   source: assumption, doc: "a rotor back from the cut on the air side of the surface turns at most at the water's speed this long (its load tells water within two 100 Hz ESC reports; stopped, it could not): a crest may have come over it unseen"}
  EST_SURF_TAU_S:   {value: 1.0,   unit: s,     min: 0.01, max: 30.0, source: assumption, doc: "the local surface's offset from the height estimate's, as the rotors' loads last bounded it, decays to 0 over this (waves move on: a third of a 3 s wave)"}
  EST_SURF_WET_M:   {value: 0.05,  unit: m,     min: 0.0, max: 0.5,   source: assumption, doc: "a rotor whose load reads water has its hub at most this far above the surface (the wetting band's upper part: the sim's band is 0.06 m)"}
  EST_SURF_MAX_M:   {value: 0.4,   unit: m,     min: 0.0, max: 3.0,   source: assumption, doc: "rotor-load verdicts bound the local surface only for hubs this near the estimate's surface (0: never; a misread far from the water moves nothing)"}
  EST_BARO_FOLD:    {value: 3.0,   unit: "1",   min: 0.0, max: 100.0, source: assumption, doc: "a pressure reading on the other side of the surface from the estimate is read in the estimate's medium for this many sigmas of the declared noise (baro_noise_hpa) past the surface, in its own beyond: the noise of a sensor at the surface is not folded into a bias (0: read every reading in its own medium)"}
  EST_GYRO_CAL_S:   {value: 1.0,   unit: s,     min: 0.0, max: 30.0,  source: assumption, doc: "gyro averaged this long at rest at boot as its bias, as ArduPilot calibrates its gyros at startup (the 3 mrad/s turn-on bias would take the bias integral tens of seconds, with a tilt error of bias / EST_ATT_KP meanwhile); moving starts it again; 0: the integral alone"}
  EST_BARO_CAL_S:   {value: 1.0,   unit: s,     min: 0.0, max: 30.0,  source: assumption, doc: "pressure averaged this long at boot to fix the surface reference (one sample carries 0.1 m of noise)"}
  EST_DR_TAU_S:     {value: 0.2,   unit: s,     min: 0.0, max: 100.0, source: assumption, doc: "under water: time constant pulling the IMU velocity towards the vehicle model's (thrust against drag); 0: IMU alone"}
  EST_BOOT_DH_M:    {value: 0.0,   unit: m,     min: -100.0, max: 1000.0, source: assumption, doc: "height at boot above standing on the pad (0: booted on the pad, as PX4 and ArduPilot assume they boot on the ground; negative: booted under water, the water over the sensor counted); sets the surface pressure reference"}
  EST_VEL_TILT:     {value: 0.5,   unit: 1/s^2, min: 0.0, max: 20.0,  source: assumption, doc: "attitude filter, GPS velocity fresh (a fix within 0.3 s): the GPS velocity's innovation turns the attitude so that the estimated horizontal acceleration moves by this times it per second (an attitude error makes a velocity error; fed back, both converge, as through an EKF's cross-covariance: with EST_POS_TAU_S 1 s a loop of 0.7 rad/s, damping 0.7); 0: off"}
  EST_ACC_AIDED:    {value: 0.0,   unit: "1",   min: 0.0, max: 1.0,   source: assumption, doc: "attitude filter, GPS velocity fresh: the accelerometer's levelling (towards the GPS-differenced acceleration, low-passed 0.3 s: it lags a braking tilt by about a tenth of it) is scaled by this; without fresh GPS velocity it levels in full. 1 with EST_VEL_TILT 0: the filter before the velocity feedback"}

external_nav:
  EV_CTRL:          {value: 21,    unit: "1",   min: 0,   max: 31,    source: "PX4 EKF2_EV_CTRL", doc: "external navigation fused (ODOMETRY, VISION_POSITION_ESTIMATE, VISION_SPEED_ESTIMATE, GPS_INPUT from a DVL, an acoustic fix or a companion, DISTANCE_SENSOR pointing down), a bitmask as EKF2_EV_CTRL: 1 horizontal position, 4 horizontal velocity, 16 range to the floor (PX4's 2 vertical position and 8 yaw are not taken); 0: none. While GPS is fresh it has priority: the aids are checked and held on standby"}
  EV_DELAY_S:       {value: 0.0,   unit: s,     min: 0.0, max: 0.5,   source: "PX4 EKF2_EV_DELAY", doc: "an aid is taken as measured this long before its own time stamp (its sensor's latency the stamp does not count); the estimate of then, from a history as long as the oldest aid taken, is corrected and the correction carried to now"}
  EV_MAX_AGE_S:     {value: 0.2,   unit: s,     min: 0.01, max: 5.0,  source: "ArduPilot EKF3 (200 ms)", doc: "an external velocity or range measured longer ago than this, against the last sensor frame, is refused as stale; a source in use with nothing accepted for twice the age of its kinds is dropped, and the vehicle says so (PX4 stops vision after twice its 200 ms interval)"}
  EV_POS_MAX_AGE_S: {value: 1.0,   unit: s,     min: 0.01, max: 5.0,  source: assumption, doc: "an external position measured longer ago than this is refused as stale (an acoustic fix arrives a few tenths of a second after the moment it is of)"}
  EV_FUTURE_S:      {value: 0.02,  unit: s,     min: 0.0, max: 1.0,   source: assumption, doc: "an aid stamped more than this after the last sensor frame is refused as from the future (a sim's aid rides in the datagram of its own frame, 2.5 ms ahead)"}
  EV_RATE_HZ:       {value: 50.0,  unit: Hz,    min: 1.0, max: 400.0, source: "PX4 (30-50 Hz vision)", doc: "each source's aids of each kind are fused at most this often (by their own time stamps): a flood does the work of this rate and no more"}
  EV_VEL_SIG_MAX:   {value: 1.0,   unit: m/s,   min: 0.01, max: 10.0, source: "ArduPilot EKF3 (1 m/s)", doc: "an external velocity with a larger 1-sigma error is refused"}
  EV_POS_SIG_MAX:   {value: 5.0,   unit: m,     min: 0.01, max: 1000.0, source: assumption, doc: "an external position with a larger 1-sigma error is refused (the Underwater GPS extension says 300 m when it has no fix)"}
  EV_VERR_MIN:      {value: 0.1,   unit: m/s,   min: 0.001, max: 5.0, source: "ArduPilot EK3_VIS_VERR_MIN", doc: "an ODOMETRY velocity without a covariance: its quality 100 means this 1-sigma error"}
  EV_VERR_MAX:      {value: 0.9,   unit: m/s,   min: 0.001, max: 5.0, source: "ArduPilot EK3_VIS_VERR_MAX", doc: "... and its quality 1 this one, linearly between"}
  EV_POS_NOISE:     {value: 0.1,   unit: m,     min: 0.001, max: 100.0, source: "PX4 EKF2_EVP_NOISE", doc: "the 1-sigma error of an external position that gives none (no covariance, or GPS_INPUT ignoring its horizontal accuracy)"}
  EV_QUAL_MIN:      {value: 1,     unit: "1",   min: 1,   max: 100,   source: assumption, doc: "an ODOMETRY of lower quality is refused (-1 failed, 0 unknown or none)"}
  EV_VEL_GATE:      {value: 3.0,   unit: sigma, min: 1.0, max: 100.0, source: "PX4 EKF2_EVV_GATE", doc: "an external velocity further from the estimate than this many sigmas (the aid's and the estimate's together) is refused"}
  EV_POS_GATE:      {value: 5.0,   unit: sigma, min: 1.0, max: 100.0, source: "PX4 EKF2_EVP_GATE", doc: "an external position further from the estimate than this many sigmas is refused"}
  EV_ACC_NSE:       {value: 0.1,   unit: m/s^2/sqrt(Hz), min: 0.001, max: 10.0, source: assumption, doc: "how fast the estimate's velocity grows uncertain between aids (its variance by this squared per second): with the aid's sigma it sets each aid's gain, as a Kalman filter's, and the gate; under water the vehicle model holds the velocity to a few cm/s"}
  EV_VEL_NSE:       {value: 0.05,  unit: m/s/sqrt(Hz), min: 0.001, max: 10.0, source: assumption, doc: "how fast the estimate's position grows uncertain between position aids (its variance by this squared per second since the last GPS fix or position aid): with the aid's sigma it sets the gain and the gate"}

schedule:
  # The tick's rates, each a whole number of sensor frames (autopilot/schedule.py). The rate
  # loop, the allocation, the rotors' media and the interface cut run every frame. The slow
  # groups run on odd frames only, one a frame (the even frames are the link's telemetry), so
  # each runs every even number of frames and together they take at most half of them.
  LOOP_RATE_HZ:     {value: 400,   unit: Hz,    min: 50,  max: 2000,  source: "ArduPilot SCHED_LOOP_RATE (400 Hz on a copter)", doc: "the sensor frame rate the schedule counts in: every period below is a whole number of these frames (the sim sends 400 Hz; a frame's own time still gives every loop its dt)"}
  ATT_LOOP_HZ:      {value: 200.0, unit: Hz,    min: 10.0, max: 2000.0, source: "ArduCopter Copter.cpp (update_flight_mode runs the attitude controllers in the 400 Hz fast loop)", doc: "attitude loop rate: a whole number of frames (400 or 200 Hz at 400 Hz frames); it runs in the frames the position loops run in, after them"}
  EST_HOR_HZ:       {value: 100.0, unit: Hz,    min: 10.0, max: 1000.0, source: "PX4 EKF2_PREDICT_US (10 ms, a whole number of IMU samples)", doc: "horizontal estimator's slow part: the vehicle model's pull under water, the history external aids are fused against and their sources' notices (the IMU's acceleration is integrated every frame); a slow group"}
  CMD_LOOP_HZ:      {value: 50.0,  unit: Hz,    min: 10.0, max: 1000.0, source: "ArduCopter Copter.cpp run_nav_updates 50 Hz (PX4's commander polls every 10 ms)", doc: "the commander's rate: failsafes, the mode's demand, the mission, floor keeping; between its runs the loops fly its last demand (a GCS request acts at once on the commander, its demand from the next run); a slow group"}
  POS_LOOP_HZ:      {value: 50.0,  unit: Hz,    min: 5.0, max: 1000.0, source: "PX4 mc_pos_control (at the local position's rate), ArduCopter run_nav_updates 50 Hz", doc: "position, velocity, height and climb loops' rate; a slow group"}

control:
  RATE_KP:          {value: 12.0,  unit: 1/s,   min: 0.0, max: 100.0, source: assumption, doc: "body-rate loop: angular acceleration per rad/s of rate error (times the inertia gives torque)"}
  RATE_KI:          {value: 4.0,   unit: 1/s^2, min: 0.0, max: 100.0, source: assumption, doc: "body-rate loop integral gain"}
  RATE_IMAX:        {value: 8.0,   unit: rad/s^2, min: 0.0, max: 50.0, source: assumption, doc: "limit of the rate integrator's angular acceleration (it holds the buoyancy righting moment at cruise pitch: 0.23 N m at 70 deg)"}
  ATT_KP:           {value: 5.0,   unit: 1/s,   min: 0.0, max: 50.0,  source: assumption, doc: "attitude loop: rate demand per rad of attitude error (quaternion error)"}
  ATT_RATE_MAX:     {value: 2.0,   unit: rad/s, min: 0.1, max: 20.0,  source: assumption, doc: "largest body-rate demand of the attitude loop"}
  HGT_KP:           {value: 1.2,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "height loop: climb demand per m of height error"}
  CLIMB_KP:         {value: 3.0,   unit: 1/s,   min: 0.0, max: 50.0,  source: assumption, doc: "climb-rate loop: vertical acceleration per m/s of climb error"}
  CLIMB_KI:         {value: 1.0,   unit: 1/s^2, min: 0.0, max: 50.0,  source: assumption, doc: "climb-rate loop integral gain"}
  CLIMB_IMAX:       {value: 3.0,   unit: m/s^2, min: 0.0, max: 20.0,  source: assumption, doc: "limit of the climb integrator's acceleration (it carries the buoyancy the feed-forward misses)"}
  CLIMB_MAX_M_S:    {value: 1.5,   unit: m/s,   min: 0.05, max: 10.0, source: assumption, doc: "largest climb or sink demand"}
  POS_KP:           {value: 0.8,   unit: 1/s,   min: 0.0, max: 10.0,  source: assumption, doc: "horizontal position loop: velocity demand per m of position error"}
  VEL_KP:           {value: 1.5,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "horizontal velocity loop: acceleration per m/s of velocity error"}
  VEL_KI:           {value: 0.3,   unit: 1/s^2, min: 0.0, max: 20.0,  source: assumption, doc: "horizontal velocity loop integral gain"}
  VEL_MAX_M_S:      {value: 2.0,   unit: m/s,   min: 0.1, max: 20.0,  source: assumption, doc: "largest horizontal speed demand"}
  LAND_SPEED_M_S:   {value: 0.5,   unit: m/s,   min: 0.05, max: 3.0,  source: assumption, doc: "descent speed when landing"}
  LAND_MISS_M:      {value: 0.19,  unit: m,     min: -1.0, max: 1.0,  source: assumption, doc: "landing: the CG this low above the surface means no deck under the feet (standing on it the CG is at 0.23 m; the lower rotors are still clear of the water): climb and retry"}
  LAND_MISS_S:      {value: 0.3,   unit: s,     min: 0.0, max: 5.0,   source: assumption, doc: "landing: the CG below LAND_MISS_M this long is a miss (the height's noise, 0.03 m at three times the declared pressure noise, dips below it for moments on the deck); under LAND_DETECT_S, so a hull in the water is caught before a touchdown would be"}
  LAND_RETRIES:     {value: 2,     unit: "1",   min: 0,   max: 10,    source: assumption, doc: "landing attempts after a miss before holding"}
  LAND_RETRY_ALT_M: {value: 1.0,   unit: m,     min: 0.3, max: 20.0,  source: assumption, doc: "height climbed to after a missed pad"}
  LAND_RETRY_S:     {value: 5.0,   unit: s,     min: 0.0, max: 120.0, source: assumption, doc: "wait there before trying again (the GPS error wanders over about 20 s)"}
  LAND_DETECT_S:    {value: 0.5,   unit: s,     min: 0.05, max: 5.0,  source: assumption, doc: "touchdown: landing, yet sinking at under a fifth of LAND_SPEED_M_S for this long; then disarm"}
  TILT_MAX_DEG:     {value: 30.0,  unit: deg,   min: 1.0, max: 80.0,  source: assumption, doc: "largest tilt the air modes ask for"}

navigation:
  WP_RADIUS_M:      {value: 0.5,   unit: m,     min: 0.05, max: 50.0, source: assumption, doc: "a waypoint is reached within this horizontal distance"}
  WP_RADIUS_W_M:    {value: 1.0,   unit: m,     min: 0.05, max: 50.0, source: assumption, doc: "the radius under water, where the position is dead-reckoned and no better than this"}
  WP_HGT_TOL_M:     {value: 0.15,  unit: m,     min: 0.02, max: 10.0, source: assumption, doc: "and within this height (or depth) of it"}
  CRUISE_PITCH_DEG: {value: 70.0,  unit: deg,   min: 65.0, max: 75.0, source: paper, doc: "pitch of the horizontal mode (Section IV: 65-75 deg)"}
  CRUISE_ROT_DEG_S: {value: 10.0, unit: deg/s, min: 1.0, max: 180.0, source: assumption, doc: "rate of the rotation into and out of the horizontal mode: turning against the buoyancy righting moment takes thrust the rotors can only push with, so a faster turn lifts the vehicle (20 deg/s: 0.2 m)"}
  CRUISE_MIN_M:     {value: 1.5,   unit: m,     min: 0.2, max: 100.0, source: assumption, doc: "an underwater leg longer than this is flown in CRUISE; shorter ones upright"}
  CRUISE_STOP_M:    {value: 0.4,   unit: m,     min: 0.0, max: 10.0,  source: assumption, doc: "CRUISE rotates back upright this far short of its target"}
  DIVE_SPEED_M_S:   {value: 1.0,   unit: m/s,   min: 0.1, max: 5.0,   source: assumption, doc: "descent speed towards the surface in a dive (under water the rotors only push up: it sinks at most 0.17 m/s)"}
  DIVE_DEPTH_M:     {value: 1.35,  unit: m,     min: 0.2, max: 100.0, source: paper, doc: "depth DIVE goes to unless told (the paper's pool depth)"}
  BREACH_ALT_M:     {value: 1.5,   unit: m,     min: 0.3, max: 100.0, source: assumption, doc: "height above the surface BREACH climbs to unless told"}
  SURFACE_DEPTH_M:  {value: 0.3,   unit: m,     min: 0.2, max: 5.0,   source: assumption, doc: "SURFACE holds the CG this deep: every rotor under water and clear of the cut band"}
  TKOFF_ALT_M:      {value: 1.5,   unit: m,     min: 0.3, max: 100.0, source: assumption, doc: "height of a NAV_TAKEOFF that gives none (NaN)"}
  RTL_ALT_M:        {value: 2.0,   unit: m,     min: 0.5, max: 100.0, source: assumption, doc: "RTL flies home at least this high, then lands on the pad"}
  DR_MAX_S:         {value: 120.0, unit: s,     min: 0.0, max: 3600.0, source: assumption, doc: "under water the dead-reckoned position is flown on for this long after the last GPS fix; then level only"}
  FLOOR_CLEAR_M:    {value: 0.5,   unit: m,     min: 0.0, max: 50.0,  source: "assumption (ArduSub keeps its depth target above the bottom)", doc: "while a fresh range to the floor is known (a DVL's DISTANCE_SENSOR), the vehicle's lowest point (the feet) keeps this far over the floor under it: no mode but STABILIZE sends it deeper, a mission leg, GUIDED target or dive below is flown at this clearance and said so (STATUSTEXT), and a mission leg that reaches its point there counts as reached and the mission goes on; a leg once held so is flown upright, not in CRUISE; 0: off. Without a range (no DVL, no bottom lock, or older than twice EV_MAX_AGE_S) nothing changes"}
  FLOOR_DECEL_M_S2: {value: 0.3,   unit: m/s^2, min: 0.01, max: 10.0, source: assumption, doc: "the deceleration FLOOR_CLEAR_M counts on: a descent is slowed to sqrt(2 x this x the height left over the clearance), so it stops there (under water the rotors brake a 0.17 m/s sink at well over this)"}
  FLOOR_TILT_DEG:   {value: 20.0,  unit: deg,   min: 1.0, max: 80.0,  source: assumption, doc: "while a fresh range to the floor is known and FLOOR_CLEAR_M is on, the position loop under water tilts at most this (else TILT_MAX_DEG_W), so that the DVL keeps the floor: looking straight down the body (dvl_pitch_deg 0) with 22.5 deg beams it loses it beyond about 37 deg of tilt over a flat floor, 27 deg nose-down up a 12 deg slope; a mount tilted towards the nose moves that window nose-down"}

pilot:
  PILOT_YAW_DEG_S:  {value: 90.0,  unit: deg/s, min: 1.0, max: 720.0, source: assumption, doc: "yaw rate at full yaw stick"}
  PILOT_TIMEOUT_S:  {value: 0.5,   unit: s,     min: 0.05, max: 10.0, source: assumption, doc: "MANUAL_CONTROL older than this counts as sticks centred"}

control_water:
  # The water gain set: each replaces the air gain of the same name without _W, blended by the
  # hull column's immersion (0 in air, 1 under water). Water adds inertia and damping and takes
  # away most of the rotors' authority (23 rad/s against 773). Tuned on the demo mission: the
  # stiffer depth loop halves the dive's overshoot of 1.35 m (0.08 -> 0.04 m); the attitude
  # and rate gains showed no measurable difference between 0.7x and 1.3x, so they equal air's.
  RATE_KP_W:        {value: 12.0,  unit: 1/s,   min: 0.0, max: 100.0, source: assumption, doc: "body-rate loop gain under water"}
  RATE_KI_W:        {value: 4.0,   unit: 1/s^2, min: 0.0, max: 100.0, source: assumption, doc: "body-rate integral gain under water"}
  ATT_KP_W:         {value: 5.0,   unit: 1/s,   min: 0.0, max: 50.0,  source: assumption, doc: "attitude loop gain under water"}
  HGT_KP_W:         {value: 2.0,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "depth loop: climb demand per m of depth error"}
  CLIMB_KP_W:       {value: 5.0,   unit: 1/s,   min: 0.0, max: 50.0,  source: assumption, doc: "climb-rate loop gain under water"}
  CLIMB_KI_W:       {value: 2.0,   unit: 1/s^2, min: 0.0, max: 50.0,  source: assumption, doc: "climb-rate integral gain under water"}
  POS_KP_W:         {value: 0.3,   unit: 1/s,   min: 0.0, max: 10.0,  source: assumption, doc: "horizontal position loop gain under water (dead reckoning). The water's actuator is slow: a tilt buys 0.2 m/s^2 at TILT_MAX_DEG_W and turns at CRUISE_ROT_DEG_S, so the loop is slow too: at 0.8 / 1.5 / 0.3 it held in a limit cycle of 0.4 m every 18 s; at 0.3 / 0.6 / 0.05 within the estimate's error"}
  VEL_KP_W:         {value: 0.6,   unit: 1/s,   min: 0.0, max: 20.0,  source: assumption, doc: "horizontal velocity loop gain under water"}
  VEL_KI_W:         {value: 0.05,  unit: 1/s^2, min: 0.0, max: 20.0,  source: assumption, doc: "horizontal velocity integral gain under water (against a current's drag)"}
  TILT_MAX_DEG_W:   {value: 45.0,  unit: deg,   min: 1.0, max: 80.0,  source: assumption, doc: "largest tilt the position loop asks for under water, where the thrust that holds the depth is weight less buoyancy (0.7 N) and a tilt pushes sideways only that times its tangent: 45 deg buys 0.2 m/s^2"}

failsafe:
  # Actions: 0 report only, 1 RTL, 2 LAND. Under water an RTL surfaces first (it breaches where
  # it is, then flies home) and a LAND becomes SURFACE: the vehicle is heavier than the water it
  # displaces, so it holds at the surface rather than sink. Each failsafe is reported by
  # STATUSTEXT, SYS_STATUS health and HEARTBEAT system_status (CRITICAL; EMERGENCY for a
  # critical battery or a lost simulator link).
  FS_GCS_ENABLE:    {value: 0,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "1: act on a lost ground station (no GCS HEARTBEAT for FS_GCS_TIMEOUT_S after one was heard). Off by default, as ArduPilot and PX4 ship it: a command-line tool that exits is not a lost ground station"}
  FS_GCS_TIMEOUT_S: {value: 5.0,   unit: s,     min: 1.0, max: 120.0, source: assumption, doc: "GCS silence (wall clock) that counts as a lost link; under water the radio is expected to be lost, so the mission goes on and the vehicle acts only if the link is still lost this long after it surfaces"}
  FS_GCS_ACTION:    {value: 1,     unit: "1",   min: 0,   max: 2,     source: assumption, doc: "lost ground station: 0 report, 1 RTL, 2 LAND"}
  FS_SIM_TIMEOUT_S: {value: 0.3,   unit: s,     min: 0.05, max: 5.0,  source: assumption, doc: "no sensor frame from the simulator for this long (wall clock) after the first: the link is lost, the rotors are commanded to stop, and it is reported"}
  FS_SIM_ACTION:    {value: 0,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "lost simulator link: 0 rotors stopped while it is lost, control goes on when frames come back (a paused lockstep sim has frozen physics); 1 also disarm"}
  BATT_LOW_V:       {value: 14.0,  unit: V,     min: 0.0, max: 60.0,  source: assumption, doc: "battery low below this bus voltage for BATT_LOW_S (4S: 3.5 V a cell); 0 off"}
  BATT_CRT_V:       {value: 13.2,  unit: V,     min: 0.0, max: 60.0,  source: assumption, doc: "battery critical below this bus voltage for BATT_LOW_S (3.3 V a cell); 0 off"}
  BATT_ARM_V:       {value: 14.8,  unit: V,     min: 0.0, max: 60.0,  source: assumption, doc: "pre-arm: the reserve; no arming below this bus voltage (3.7 V a cell, about a quarter of the charge); 0 off"}
  BATT_LOW_S:       {value: 3.0,   unit: s,     min: 0.0, max: 60.0,  source: assumption, doc: "a threshold must be crossed this long (sim time) before it counts: the bus sags under a thrust peak"}
  BATT_FS_LOW_ACT:  {value: 1,     unit: "1",   min: 0,   max: 2,     source: assumption, doc: "battery low: 0 report, 1 RTL, 2 LAND"}
  BATT_FS_CRT_ACT:  {value: 2,     unit: "1",   min: 0,   max: 2,     source: assumption, doc: "battery critical: 0 report, 1 RTL, 2 LAND"}
  FENCE_ENABLE:     {value: 1,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "1: the altitude and depth fences are on (also checked against the mission before arming in AUTO)"}
  FENCE_ALT_M:      {value: 10.0,  unit: m,     min: 1.0, max: 1000.0, source: assumption, doc: "maximum height above the water surface; RTL flies home below it"}
  FENCE_DEPTH_M:    {value: 2.5,   unit: m,     min: 0.3, max: 1000.0, source: assumption, doc: "maximum depth of the CG below the surface"}
  FENCE_MARGIN_M:   {value: 0.3,   unit: m,     min: 0.0, max: 10.0,  source: assumption, doc: "a breached fence clears this far back inside it"}
  FENCE_ACTION:     {value: 1,     unit: "1",   min: 0,   max: 2,     source: assumption, doc: "fence breached: 0 report, 1 RTL, 2 LAND"}
  FS_CROSS_S:       {value: 4.0,   unit: s,     min: 0.0, max: 60.0,  source: assumption, doc: "a surface crossing not done in this long is aborted (counted from the band: the naviator's dives take about 0.6 s, its breaches 0.9 s); 0 off"}
  FS_CROSS_BAND_M:  {value: 0.5,   unit: m,     min: 0.1, max: 5.0,   source: assumption, doc: "a crossing starts when the mode asks for the side of the surface the CG is not on and the rotors are split between the media or the CG is this close to the surface, on either side; a bounce or a one-layer vehicle bobbing is the same crossing"}
  FS_CROSS_ACTION:  {value: 1,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "crossing timeout: 0 report, 1 back to the medium it came from (BREACH to BREACH_ALT_M, or DIVE to DIVE_DEPTH_M)"}
  EST_GPS_GATE_M:   {value: 3.0,   unit: m,     min: 0.0, max: 100.0, source: assumption, doc: "a GPS fix this far from the estimate while GPS is continuous is refused (a glitch, or a diverged estimate); 0: none refused"}
  EST_VEL_GATE_M_S: {value: 5.0,  unit: m/s,   min: 0.0, max: 100.0, source: assumption, doc: "a GPS velocity this far from the estimate's is refused with its fix, at any time (the IMU-integrated velocity is good to a fraction of this); 0: none refused"}
  EST_GPS_RESET_S:  {value: 5.0,   unit: s,     min: 0.5, max: 120.0, source: assumption, doc: "after refusing GPS this long the estimator resets its position to GPS"}
  FS_EKF_S:         {value: 1.0,   unit: s,     min: 0.1, max: 30.0,  source: assumption, doc: "GPS refused this long, or the barometer implausible (not fused) this long, or any estimate not finite, is estimator divergence"}
  FS_EKF_ACTION:    {value: 1,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "estimator divergence: 0 report, 1 LAND where it is, level, without the horizontal position (SURFACE under water)"}

link:
  MAV_SYS_ID:       {value: 1,     unit: "1",   min: 1,   max: 250,   source: assumption, doc: "the vehicle's MAVLink system id, as PX4's MAV_SYS_ID: hauv-autopilot --instance N starts with N + 1 (PX4's -i N), --sysid or a parameter file sets it; a set from a ground station is kept (--state-dir) and takes effect at the next start"}

identity:
  MAV_IDENTITY:     {value: 0,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "what the vehicle presents itself as: 0 generic (MAV_AUTOPILOT_GENERIC, ArduCopter's mode numbers, which MAVProxy decodes), 1 px4 (MAV_AUTOPILOT_PX4, PX4's mode numbers and names and PX4's parameter names beside ours, params/px4.yaml: what QGroundControl's PX4 plugin and MAVSDK's PX4 path expect); hauv-autopilot/hauv-sitl --identity sets it; a set from a ground station is kept (--state-dir) and takes effect at the next start"}
