# Study case 2 (SPEC §5), elastic variant: straight guideway, 500 km/h, random panel-arrangement
# errors < 5 mm (each 12.58 m panel displaced as a rigid unit, walls independent).
extends: model2-calibrated.yaml
name: straight-panel-elastic
description: case 2, straight, 500 km/h, panel errors < 5 mm, elastic middle car
seed: 1
simulation:
  dt: 0.0005
  duration: 20.0
  settle: 1.5
train:
  speed_kmh: 500
  levitation: circuits
em:
  panel_error: 0.005
