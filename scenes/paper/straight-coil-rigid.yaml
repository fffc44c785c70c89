# Study case 1, rigid variant: as straight-coil-elastic.yaml with the middle car rigid (same mass
# and inertia as the elastic model).
extends: straight-coil-elastic.yaml
name: straight-coil-rigid
description: case 1, straight, 500 km/h, coil errors < 5 mm, rigid middle car
train:
  cars:
    car2: {body: rigid, mass_from_beam: true}
