# The control case of the paper's argument: the naviator's hull, mass and rotors, one rotor
# per arm in the arm plane (a flat quad, as the Loon Copter is). With one layer no rotor is
# clear of the surface while the others cross: every rotor is cut at once.
doc: "the naviator's hull and rotors, one rotor per arm in the arm plane (one layer)"
base: naviator

rotors:
  - {arm_deg:   45.0, spin: ccw}
  - {arm_deg:  -45.0, spin: cw}
  - {arm_deg: -135.0, spin: ccw}
  - {arm_deg:  135.0, spin: cw}
