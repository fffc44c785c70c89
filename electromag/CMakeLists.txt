# electromag/: guideway geometry and coil layout, mutual inductances, circuits, EM forces.
mg_area_library(mg_electromag
  guideway.c
  em_mutual.c
  em_circuit.c
  em_layout.c
  em.c
  em_curve.c
  em_table.c
)
target_link_libraries(mg_electromag PUBLIC mg_base)
