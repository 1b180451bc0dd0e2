# PX4's names for the parameters QGroundControl's PX4 plugin reads (its vehicle setup
# components and summaries: src/AutoPilotPlugins/PX4/, src/FirmwarePlugin/PX4/) and MAVSDK's
# PX4 path sets (MIS_TAKEOFF_ALT, RTL_RETURN_ALT, MPC_XY_CRUISE). Served only under
# MAV_IDENTITY 1 (px4), after the autopilot's own names; without them QGroundControl shows its
# "parameters missing" dialog and asks for a setup.
#
# aliases: PX4's name -> ours. One value, declared once (ours): a set of either sets it, with
# our unit and bounds; a vehicle's or the world's value is seen only.
# shown: read-only views of ours where PX4's meaning is close but not the same.
# The groups after them are PX4's names that have no meaning here, each read-only with a value
# that says what is true of this vehicle (no RC receiver, sensors calibrated by construction).

aliases:
  MIS_TAKEOFF_ALT:  TKOFF_ALT_M
  RTL_RETURN_ALT:   RTL_ALT_M
  MPC_XY_VEL_MAX:   VEL_MAX_M_S
  MPC_XY_CRUISE:    VEL_MAX_M_S
  MPC_Z_VEL_MAX_UP: CLIMB_MAX_M_S
  MPC_Z_VEL_MAX_DN: CLIMB_MAX_M_S
  MPC_LAND_SPEED:   LAND_SPEED_M_S
  MPC_TILTMAX_AIR:  TILT_MAX_DEG
  NAV_ACC_RAD:      WP_RADIUS_M
  GF_MAX_VER_DIST:  FENCE_ALT_M
  BAT1_N_CELLS:     battery_cells

shown:
  RTL_DESCEND_ALT:  RTL_ALT_M
  COM_RC_LOSS_T:    PILOT_TIMEOUT_S

airframe:
  SYS_AUTOSTART:    {value: 12001, unit: "1", min: 0, max: 9999999, source: px4, doc: "PX4's airframe number, nonzero: the airframe is set up (12001 is PX4's coaxial octocopter, as the naviator; the airframe here is the vehicle file, --vehicle)"}

sensors:
  SYS_HAS_MAG:      {value: 1,     unit: "1", min: 0, max: 1,  source: px4, doc: "a magnetometer is fitted (HIL_SENSOR's)"}
  CAL_GYRO0_ID:     {value: 1,     unit: "1", min: 0, max: 16777215, source: px4, doc: "nonzero: the gyro is calibrated (the simulator's IMU needs no calibration)"}
  CAL_ACC0_ID:      {value: 1,     unit: "1", min: 0, max: 16777215, source: px4, doc: "nonzero: the accelerometer is calibrated (the simulator's IMU needs no calibration)"}
  CAL_MAG0_ID:      {value: 1,     unit: "1", min: 0, max: 16777215, source: px4, doc: "nonzero: the magnetometer is calibrated (the simulator's needs no calibration)"}
  CAL_MAG1_ID:      {value: 0,     unit: "1", min: 0, max: 16777215, source: px4, doc: "0: no second magnetometer"}
  CAL_MAG2_ID:      {value: 0,     unit: "1", min: 0, max: 16777215, source: px4, doc: "0: no third magnetometer"}

radio:
  COM_RC_IN_MODE:   {value: 1,     unit: "1", min: 0, max: 4,  source: px4, doc: "1: MAVLink MANUAL_CONTROL (a joystick) only, no RC receiver; QGroundControl then needs no radio or flight-mode switch setup"}
  RC_MAP_ROLL:      {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel (MANUAL_CONTROL's y is roll)"}
  RC_MAP_PITCH:     {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel (MANUAL_CONTROL's x is pitch)"}
  RC_MAP_YAW:       {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel (MANUAL_CONTROL's r is yaw)"}
  RC_MAP_THROTTLE:  {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel (MANUAL_CONTROL's z is throttle)"}
  RC_MAP_FLAPS:     {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel"}
  RC_MAP_AUX1:      {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel"}
  RC_MAP_AUX2:      {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no RC channel"}
  RC_MAP_MODE_SW:   {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no mode switch (modes come by MAVLink)"}
  RC_MAP_FLTMODE:   {value: 0,     unit: "1", min: 0, max: 18, source: px4, doc: "0: no flight-mode channel (modes come by MAVLink)"}
  COM_FLTMODE1:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 1"}
  COM_FLTMODE2:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 2"}
  COM_FLTMODE3:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 3"}
  COM_FLTMODE4:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 4"}
  COM_FLTMODE5:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 5"}
  COM_FLTMODE6:     {value: -1,    unit: "1", min: -1, max: 100, source: px4, doc: "-1: no mode on switch position 6"}

safety:
  NAV_RCL_ACT:      {value: 0,     unit: "1", min: 0, max: 6,  source: px4, doc: "0: no RC-loss failsafe (no RC receiver; a lost ground station is FS_GCS_ENABLE's)"}
  RTL_LAND_DELAY:   {value: 0.0,   unit: s,   min: -1.0, max: 300.0, source: px4, doc: "0: RTL lands as soon as it is home"}
  # made of ours at each read (autopilot/paramtable.py's DERIVED): PX4 numbers them otherwise
  NAV_DLL_ACT:      {value: 0,     unit: "1", min: 0, max: 6,  source: px4, doc: "data-link loss: 0 off, 2 Return, 3 Land, as FS_GCS_ENABLE and FS_GCS_ACTION say (0 also for their report only); set those"}
  COM_LOW_BAT_ACT:  {value: 0,     unit: "1", min: 0, max: 3,  source: px4, doc: "low battery: 0 warning, 2 Land, 3 Return then Land, as BATT_FS_LOW_ACT and BATT_FS_CRT_ACT say (0 where the low level only reports); set those"}

battery:
  # put in at load from the cell table (params/vehicle.yaml battery_ocv_cell_v, paramtable's
  # DERIVED): the values here are not read
  BAT1_V_CHARGED:   {value: 0.0,   unit: V,   min: 0.0, max: 5.0, source: px4, doc: "a full cell's voltage: the battery table's last (the sim's open-circuit voltage at full charge)"}
  BAT1_V_EMPTY:     {value: 0.0,   unit: V,   min: 0.0, max: 5.0, source: px4, doc: "an empty cell's voltage: the battery table's first (at no charge left); the failsafes use BATT_LOW_V and BATT_CRT_V, bus voltages"}
