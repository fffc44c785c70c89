# Elastic beam chain: analytic and FE references, ring-down, static sag, damping, calibration.
mg_test(test_beam SOURCES test_beam.c LIBS mg_bodies
  CASES eb_free_free eb_pinned timoshenko_pinned model2_fe36 model2_fe_converged
        ringdown_free ringdown_ends ringdown_springs static_sag_dworldstep static_sag_quickstep
        damping_ratio calibrate_suspension calibrate_free calibrate_one_target calibrate_refuses
        bad_input builder_layout)
