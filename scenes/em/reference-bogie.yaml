# The reference bogie of SPEC §3 for `maglev em-curve`: 8 SC coils (4 per side, 1.07 x 0.50 m,
# 700 kA, pole pitch 1.35 m, planes at y = +-1.40 m) passing null-flux figure-eight coils
# (0.35 x 0.34 m loops at 0.449 m pitch, L/R = 30 ms, cross-connected left/right through a cable
# of 20 % resistance) and LSM coils (0.80 x 0.60 m at 0.9 m pitch, 0.20 m behind), walls at
# y = +-1.55 m (gap 0.15 m). Every value below is the default, written out for reference.
# The train section comes from the reference train (em-curve uses only em: and guideway:).
extends: ../train/reference.yaml
name: reference-bogie
description: SPEC §3 reference bogie and ground coils for the EDS characteristic (em-curve)
guideway:
  radius: 0
  panel_length: 12.58
  wall_y: 1.55
em:
  sc_per_side: 4
  sc_length: 1.07
  sc_height: 0.50
  sc_pitch: 1.35
  sc_mmf: 700000
  sc_y: 1.40
  sc_lr_polarity: 1
  sc_flux_conserving: false
  lev_per_panel: 28
  lev_pitch: 0.449
  lev_length: 0.35
  lev_height: 0.34
  lev_offset: 0.175
  lev_loop_inductance: 0.7207e-6
  lev_loop_mutual: 0.1422e-6
  lev_resistance: 57.52e-6
  cable_resistance: 0.2
  circuit: cross
  lsm_on: true
  lsm_per_panel: 14
  lsm_pitch: 0.9
  lsm_length: 0.80
  lsm_height: 0.60
  lsm_gap: 0.20
  lsm_load_angle: 1.5707963267948966
  window: 2.5
  coupling_range: 2.5
  tables: true
  coil_error: 0
  panel_error: 0
