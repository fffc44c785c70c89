# EM solver tests: mutual inductance, circuits, the solver's physics, inputs, the EDS curve.
mg_test(test_em_mutual SOURCES test_em_mutual.c LIBS mg_electromag
        CASES test_vector closed_form_vs_neumann gradient_vs_fd figure_eight_null)
