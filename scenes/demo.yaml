# The default scene of `make demo`: the reference train at 500 km/h on a straight guideway.
extends: train/reference.yaml
name: demo
description: reference train, 500 km/h, straight guideway
simulation:
  duration: 4.0
  settle: 1.0
