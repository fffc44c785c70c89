# Written by `maglev calibrate`: model2.yaml with E_end, E_mid of car car2 fitted on support suspension.
# vertical mode 1: target 10.5 Hz, achieved 10.5 Hz (residual -4.54e-11)
# vertical mode 3: target 26.3 Hz, achieved 26.3 Hz (residual +7.89e-11)
extends: model2.yaml
train:
  cars:
    car2:
      beam:
        e_end: 12333777.9
        e_mid: 176219692
