# The reference train of SPEC §1: three car bodies on four articulated bogies,
#   B1 -- car 1 (lead) -- B2 -- car 2 (middle) -- B3 -- car 3 (tail) -- B4
# with the secondary suspension tuned to 1.2 Hz bounce and (lower sway-roll mode) sway at 15 %
# damping; anti-roll bars make that sway tuning possible.
# Every other scene extends this file; it runs as it is (levitation: linear, straight guideway).
name: reference
description: reference three-car train on four articulated bogies, linear levitation, straight guideway
seed: 1
simulation:
  dt: 0.0005
  duration: 5.0
  settle: 2.0
  stepper: quickstep
  iterations: 25            # QuickStep with over-relaxation 1.5: the elastic car's accelerations
  sor_w: 1.5                # match dWorldStep within 0.01 % (20 iterations at W 1.3: x3.7 noise)
train:
  speed_kmh: 500
  start_s: 200.0
  levitation: linear
  cars:
    car1:
      body: rigid
      length: 28.0
      mass: 20000
      box: [28.0, 2.9, 3.1]
      front_support: 7.0      # B1 sits 21.0 m ahead of the inner end (B2)
      rear_support: 28.0
      suspension: {roll_stiffness: 3.5e6}   # anti-roll bars: lower sway-roll mode at 1.2 Hz
    car2:
      body: rigid
      length: 24.3
      mass_from_beam: true    # the rigid variant has the elastic model's mass and inertia
      front_support: 0.0
      rear_support: 24.3
      suspension: {roll_stiffness: 2.8e6}
    car3:
      body: rigid
      length: 28.0
      mass: 20000
      box: [28.0, 2.9, 3.1]
      front_support: 0.0
      rear_support: 21.0
      suspension: {roll_stiffness: 3.5e6}
  bogie:
    mass: 5600
    box: [4.8, 3.0, 1.0]
  linear:
    kz: 5.0e6
    ky: 3.0e6
    cz: 6.0e4
    cy: 4.0e4
guideway:
  radius: 0
  panel_length: 12.58
