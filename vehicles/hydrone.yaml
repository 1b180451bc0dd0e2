# A dual-propulsion vehicle after HyDrone (Drews-Jr, Alves Neto, Horn; FURG): 4 arms, an air
# propeller above and a separate water thruster below each. Published (its Gazebo model): the
# mass, the hubs at +/-0.197 m, the air rotors 0.035 m above the CG and the thrusters 0.055 m
# below it. Everything else is declared here as an assumption, with the reason.
doc: "after HyDrone (FURG): 4 arms, an air propeller above and a water thruster below each"
base: naviator

table_i:
  mass_kg: {value: 1.93, source: "HyDrone Gazebo model", doc: "total mass"}
  iyy_kg_m2: {value: 2.9e-2, source: assumption, doc: "the naviator's I_yy scaled by mass and by the square of the hub radius (0.279 m against 0.3 m)"}
  g_water_m_s2: {value: 0.35, source: assumption, doc: "slightly heavy in water, as the naviator: unpowered it sinks slowly"}
  omega_max_water_rad_s: {value: 1.0, source: assumption, doc: "the air propellers are not run under water: the thrusters drive it there"}
geometry:
  ixx_kg_m2: {value: 2.9e-2, source: assumption, doc: "equal to I_yy: the frame is symmetric under a 90 degree turn"}
  izz_kg_m2: {value: 5.0e-2, source: assumption, doc: "the naviator's I_zz scaled as I_yy"}
  arm_length_m: {value: 0.2786, source: "HyDrone Gazebo model", doc: "hub radius of the +/-0.197 m hubs: the hull's arm tubes reach them"}
  column_gap_m: {value: 0.09, source: "HyDrone Gazebo model", doc: "air rotor to thruster on an arm (0.035 + 0.055 m): the motor pods span it"}
  arm_z_m: {value: 0.01, source: "HyDrone Gazebo model", doc: "the arm plane midway between the air rotors and the thrusters"}

rotor_types:
  thruster:
    doc: "a small water thruster (assumption: a 70 mm ROV thruster, about 15 N at 150 rad/s in water)"
    k_t_m4: 6.7e-7
    k_q_m5: 4.0e-9
    rotor_inertia_kg_m2: 1.0e-5
    rotor_radius_m: 0.035
    motor_ke_v_s_rad: 0.08
    motor_resistance_ohm: 0.2
    motor_current_max_a: 15.0
    omega_max_air_rad_s: 150.0
    omega_max_water_rad_s: 150.0

# Motor order: the four air propellers (PX4 quad_x order), then the four thrusters below them.
rotors:
  - {x_m:  0.197, y_m:  0.197, z_m: -0.035, spin: ccw}
  - {x_m: -0.197, y_m: -0.197, z_m: -0.035, spin: ccw}
  - {x_m:  0.197, y_m: -0.197, z_m: -0.035, spin: cw}
  - {x_m: -0.197, y_m:  0.197, z_m: -0.035, spin: cw}
  - {x_m:  0.197, y_m:  0.197, z_m: 0.055, spin: cw, type: thruster}
  - {x_m: -0.197, y_m: -0.197, z_m: 0.055, spin: cw, type: thruster}
  - {x_m:  0.197, y_m: -0.197, z_m: 0.055, spin: ccw, type: thruster}
  - {x_m: -0.197, y_m:  0.197, z_m: 0.055, spin: ccw, type: thruster}
