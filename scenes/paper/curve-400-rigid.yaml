# Study case 4, rigid variant.
extends: curve-400-elastic.yaml
name: curve-400-rigid
description: case 4, curve R 8000 m, cant 0.1745 rad, 400 km/h, rigid middle car
train:
  cars:
    car2: {body: rigid, mass_from_beam: true}
