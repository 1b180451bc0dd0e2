# The paper's octo-quad ("Naviator", Moreno Maia, Soni and Diez-Garias): 4 arms with two
# coaxial counter-rotating rotors each. Its values are the declarations of params/vehicle.yaml
# (Table I and the assumptions beside it); this file adds the rotor table.
doc: "the paper's octo-quad: 4 arms, two coaxial counter-rotating 11 inch rotors each (Table I)"

# In motor order: PX4 octa_cox and ArduPilot OCTAQUAD X agree on it (motors 1-4 upper, 5-8
# lower). arm_deg from body x towards body y (45 = front right); spin seen from above (a CCW
# rotor pushes the body to yaw clockwise, +z in FRD).
rotors:
  - {arm_deg:   45.0, layer: upper, spin: ccw}
  - {arm_deg:  -45.0, layer: upper, spin: cw}
  - {arm_deg: -135.0, layer: upper, spin: ccw}
  - {arm_deg:  135.0, layer: upper, spin: cw}
  - {arm_deg:  -45.0, layer: lower, spin: ccw}
  - {arm_deg:   45.0, layer: lower, spin: cw}
  - {arm_deg:  135.0, layer: lower, spin: ccw}
  - {arm_deg: -135.0, layer: lower, spin: cw}
