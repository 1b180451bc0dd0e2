# The default world, so that every mission file means the same thing: the water surface is
# altitude 0 everywhere and home is the centre of a launch pad flush with it. Around the pad is
# water 3 m deep (pool floor at altitude -3). A relative altitude below 0 is a depth.
# Declared like vehicle.yaml; densities and gravity are Table I's and live there.

site:
  home_lat_deg:         {value: 40.5215,  unit: deg,       min: -89.0, max: 89.0,  source: assumption, doc: "home latitude (a pool at Rutgers, New Brunswick NJ)"}
  home_lon_deg:         {value: -74.4613, unit: deg,       min: -180.0, max: 180.0, source: assumption, doc: "home longitude"}
  surface_alt_amsl_m:   {value: 20.0,     unit: m,         min: -400.0, max: 5000.0, source: assumption, doc: "altitude of the water surface above mean sea level (GPS altitudes are AMSL)"}
  sea_level_pressure_hpa: {value: 1013.25, unit: hPa,      min: 870.0, max: 1085.0, source: assumption, doc: "ISA sea-level pressure; the air column above the surface follows the ISA lapse"}
  air_temperature_degc: {value: 20.0,     unit: degC,      min: -40.0, max: 50.0,  source: assumption, doc: "air temperature reported by the pressure sensor in air"}
  water_temperature_degc: {value: 24.0,   unit: degC,      min: 0.0,   max: 40.0,  source: assumption, doc: "water temperature reported by the pressure sensor under water"}
  mag_intensity_gauss:  {value: 0.507,    unit: gauss,     min: 0.2,   max: 0.7,   source: assumption, doc: "Earth field strength at home (WMM, New Jersey)"}
  mag_declination_deg:  {value: -12.6,    unit: deg,       min: -180.0, max: 180.0, source: assumption, doc: "magnetic declination, east positive"}
  mag_inclination_deg:  {value: 66.6,     unit: deg,       min: -90.0, max: 90.0,  source: assumption, doc: "magnetic inclination, down positive"}

water:
  water_depth_m:        {value: 3.0,      unit: m,         min: 0.3,   max: 1000.0, source: assumption, doc: "depth of the pool floor below the surface (where a sloped floor is: at floor_ref_n_m, floor_ref_e_m)"}
  floor_slope_deg:      {value: 0.0,      unit: deg,       min: 0.0,   max: 45.0,  source: assumption, doc: "the floor's slope (0: flat); uphill it rises to the surface and stays there (a shore)"}
  floor_downhill_deg:   {value: 0.0,      unit: deg,       min: -360.0, max: 360.0, source: assumption, doc: "the direction the floor falls away towards, clockwise from north"}
  floor_ref_n_m:        {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "north of the point where a sloped floor is water_depth_m deep (0: home, the pad's centre)"}
  floor_ref_e_m:        {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "east of that point"}
  pad_size_m:           {value: 2.0,      unit: m,         min: 0.0,   max: 100.0, source: assumption, doc: "side of the square launch pad centred on home, deck flush with the surface; 0 removes it"}
  pad_thickness_m:      {value: 0.3,      unit: m,         min: 0.01,  max: 10.0,  source: assumption, doc: "deck thickness below the surface; water flows under it"}

contact:
  contact_stiffness_n_m: {value: 3000.0,  unit: N/m,       min: 10.0,  max: 1.0e6, source: assumption, doc: "penalty spring per contact point (feet, rotor hubs, column ends): about 1.6 mm of sag standing on four feet"}
  contact_damping_n_s_m: {value: 60.0,    unit: N s/m,     min: 0.0,   max: 1.0e4, source: assumption, doc: "penalty damper per contact point (compression only)"}
  contact_friction:     {value: 0.6,      unit: "1",       min: 0.0,   max: 2.0,   source: assumption, doc: "Coulomb friction coefficient of deck and floor"}
  contact_slip_m_s:     {value: 0.1,      unit: m/s,       min: 1.0e-4, max: 1.0,  source: assumption, doc: "slip speed below which friction is linear in speed (regularised Coulomb; lower makes the RK4 step stiff)"}

sea:
  wave_hs_m:            {value: 0.0,      unit: m,         min: 0.0,   max: 2.0,   source: assumption, doc: "significant wave height Hs = 4 sqrt(m0) of irregular linear waves (0: the flat pool)"}
  wave_tp_s:            {value: 3.0,      unit: s,         min: 0.5,   max: 20.0,  source: assumption, doc: "peak period of the JONSWAP spectrum"}
  wave_dir_deg:         {value: 0.0,      unit: deg,       min: -360.0, max: 360.0, source: assumption, doc: "direction the waves travel towards, clockwise from north"}
  wave_spread_deg:      {value: 0.0,      unit: deg,       min: 0.0,   max: 90.0,  source: assumption, doc: "standard deviation of the components' directions (0: long-crested)"}
  wave_gamma:           {value: 3.3,      unit: "1",       min: 1.0,   max: 7.0,   source: assumption, doc: "JONSWAP peak enhancement (1: Pierson-Moskowitz; 3.3 the mean of the JONSWAP measurements, Hasselmann et al. 1973)"}
  wave_components:      {value: 32,       unit: "1",       min: 4,     max: 256,   source: assumption, doc: "linear components summed, one in each equal frequency bin of 0.6-3 times the peak's, drawn from the sim's seed"}
  current_n_m_s:        {value: 0.0,      unit: m/s,       min: -3.0,  max: 3.0,   source: assumption, doc: "uniform current, north component (the water's velocity over the floor)"}
  current_e_m_s:        {value: 0.0,      unit: m/s,       min: -3.0,  max: 3.0,   source: assumption, doc: "uniform current, east component"}

acoustic_base:
  usbl_base_n_m:        {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "the acoustic positioning base (topside transceiver), north of home: at the pad"}
  usbl_base_e_m:        {value: 0.0,      unit: m,         min: -1.0e4, max: 1.0e4, source: assumption, doc: "the base, east of home"}
  usbl_base_depth_m:    {value: 0.5,      unit: m,         min: 0.0,   max: 100.0, source: assumption, doc: "depth of the base's transducer below the surface (hung under the pad's deck)"}
