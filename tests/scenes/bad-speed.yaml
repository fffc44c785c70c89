# A broken scene for the CLI tests: the speed is out of range (line 5).
extends: ../../scenes/demo.yaml
name: bad-speed
train:
  speed_kmh: -5
