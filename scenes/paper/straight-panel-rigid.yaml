# Study case 2, rigid variant.
extends: straight-panel-elastic.yaml
name: straight-panel-rigid
description: case 2, straight, 500 km/h, panel errors < 5 mm, rigid middle car
train:
  cars:
    car2: {body: rigid, mass_from_beam: true}
