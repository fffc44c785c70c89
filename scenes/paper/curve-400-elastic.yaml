# Study case 4 (SPEC §5), elastic variant: the curve of case 3 at 400 km/h (panel passing 8.8 Hz).
extends: curve-500-elastic.yaml
name: curve-400-elastic
description: case 4, curve R 8000 m, cant 0.1745 rad, 400 km/h, elastic middle car
train:
  speed_kmh: 400
