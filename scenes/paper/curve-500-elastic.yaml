# Study case 3 (SPEC §5), elastic variant: circular curve R = 8000 m with cant 0.1745 rad, entered
# directly, 500 km/h. The ground coils sit on straight 12.58 m panels (chords), so the coil line is
# a polygon: the panel-passing frequency v/12.58 m (11.0 Hz) excites the car.
extends: model2-calibrated.yaml
name: curve-500-elastic
description: case 3, curve R 8000 m, cant 0.1745 rad, 500 km/h, elastic middle car
seed: 1
simulation:
  dt: 0.0005
  duration: 20.0
  settle: 1.5
train:
  speed_kmh: 500
  levitation: circuits
guideway:
  radius: 8000
  cant: 0.1745
  curve_direction: left
