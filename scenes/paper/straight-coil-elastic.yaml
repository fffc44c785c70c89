# Study case 1 (SPEC §5), elastic variant: straight guideway, 500 km/h, random coil-arrangement
# errors < 5 mm (each figure-eight independently, y and z), full electromagnetic model, elastic
# middle car (MODEL-2 calibrated to f1 = 10.5 Hz, f3 = 26.3 Hz on its suspension).
extends: model2-calibrated.yaml
name: straight-coil-elastic
description: case 1, straight, 500 km/h, coil errors < 5 mm, elastic middle car
seed: 1
simulation:
  dt: 0.0005
  duration: 20.0
  settle: 1.5
train:
  speed_kmh: 500
  levitation: circuits
em:
  coil_error: 0.005
