# The default scene of `make demo`: the reference train at 500 km/h on a straight guideway with
# random coil-arrangement errors (< 5 mm), quick linear levitation model (which follows the
# irregular coil line). For the full electromagnetic model see scenes/paper/.
extends: train/reference.yaml
name: demo
description: reference train, 500 km/h, straight guideway, coil errors < 5 mm, linear levitation
simulation:
  duration: 10.0
  settle: 1.0
em:
  coil_error: 0.005
