# The autopilot's parameters. Names are at most 16 characters: the MAVLink parameter service
# (a later issue) serves these declarations as they are. Vehicle constants (K_T, arm length,
# rotor table, omega limits) are read from vehicle.yaml, declared there once.

allocation:
  ALLOC_OMEGA_MIN:  {value: 0.0,   unit: rad/s, min: 0.0, max: 200.0, source: assumption, doc: "lowest speed the allocator asks of a running rotor (0: rotors may stop)"}
  ALLOC_ITER:       {value: 6,     unit: "1",   min: 1,   max: 20,    source: assumption, doc: "bisection steps when the demand is out of reach (each halves the remaining error of the kept fraction)"}

interface_cut:
  CUT_ENABLE:       {value: 1,     unit: "1",   min: 0,   max: 1,     source: assumption, doc: "1: each rotor is cut while it crosses the surface (Section III); 0: never, to measure what the cut is worth"}
  CUT_BAND_M:       {value: 0.08,  unit: m,     min: 0.0, max: 1.0,   source: assumption, doc: "half-width of the cut zone around the surface, measured at the rotor hub (the sim's wetting band is 0.06 m)"}
  CUT_LEAD_S:       {value: 0.08,  unit: s,     min: 0.0, max: 2.0,   source: assumption, doc: "the zone grows by this time times the rotor's speed towards the surface: a braking rotor needs about 60 ms to stop"}
  CUT_FLOOR:        {value: 0.0,   unit: "1",   min: 0.0, max: 1.0,   source: assumption, doc: "fraction of its limit a cut rotor may still turn at (0: stopped)"}
  CUT_RAMP_S:       {value: 0.15,  unit: s,     min: 0.0, max: 5.0,   source: assumption, doc: "time to ramp a rotor back to full authority once it is clear of the zone"}
