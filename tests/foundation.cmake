# Foundation tests: guideway geometry, scene files, the rigid train.
mg_test(test_guideway SOURCES test_guideway.c LIBS mg_electromag CASES straight_frame curve_frame_orthonormal curve_project_roundtrip panel_sagitta)
mg_test(test_scene SOURCES test_scene.c CASES valid_minimal unknown_key duplicate_key wrong_type
        out_of_range missing_required missing_extends yaml_syntax semantic extends_merge
        resolved_roundtrip docs_in_step)
mg_test(test_train SOURCES test_train.c CASES static_deflection bounce_frequency sway_frequency determinism
        divergence_stops_cleanly)
mg_test(test_curve SOURCES test_curve.c CASES balance_speed cant_deficiency_sign panel_passing_peak)
mg_test(test_paper SOURCES test_paper.c LABELS paper
        CASES straight_coil_rigid straight_coil_elastic straight_panel_rigid straight_panel_elastic
              curve_500_rigid curve_500_elastic curve_400_rigid curve_400_elastic)
mg_test(test_stability SOURCES test_stability.c CASES decays_with_yaw_dampers grows_without_yaw_dampers)
mg_test(test_elastic SOURCES test_elastic.c CASES quickstep_matches_direct)
