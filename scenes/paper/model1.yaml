# MODEL-1 of the study (SPEC §2): the middle car as a uniform elastic Timoshenko beam with the
# same total mass as MODEL-2. Extends the reference train.
extends: ../train/reference.yaml
name: model1
description: reference train with the elastic middle car, MODEL-1 (uniform)
train:
  cars:
    car2:
      body: elastic
      length: 24.3
      beam:
        radius: 2.052
        nodes: 37
        end_length: 0
        e_end: 8.0e7
        e_mid: 8.0e7
        rho_end: 36.65
        rho_mid: 36.65
        poisson: 0.3
        damping_ratio: 0.02
        damping_hz: 10.5
