# Study case 3, rigid variant.
extends: curve-500-elastic.yaml
name: curve-500-rigid
description: case 3, curve R 8000 m, cant 0.1745 rad, 500 km/h, rigid middle car
train:
  cars:
    car2: {body: rigid, mass_from_beam: true}
