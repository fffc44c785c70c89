# Foundation tests: guideway geometry, scene files, the rigid train.
mg_test(test_guideway SOURCES test_guideway.c LIBS mg_electromag CASES straight_frame curve_frame_orthonormal curve_project_roundtrip panel_sagitta)
