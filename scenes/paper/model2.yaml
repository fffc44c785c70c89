# MODEL-2 of the study (Table 2, as published; SPEC §2): the middle car as a non-uniform elastic
# Timoshenko beam, 37 nodes, stiff heavy end zones of 3.275 m. Extends the reference train.
extends: ../train/reference.yaml
name: model2
description: reference train with the elastic middle car, MODEL-2 (non-uniform, Table 2 as published)
train:
  cars:
    car2:
      body: elastic
      length: 24.3
      beam:
        radius: 2.052
        nodes: 37
        end_length: 3.275
        e_end: 4.0e7
        e_mid: 3.0e7
        rho_end: 90.0
        rho_mid: 16.96
        poisson: 0.3
        damping_ratio: 0.02
        damping_hz: 10.5
