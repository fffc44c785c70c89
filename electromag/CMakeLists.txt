# electromag/: guideway geometry and coil layout, mutual inductances, circuits, EM forces.
mg_area_library(mg_electromag
  guideway.c
)
target_link_libraries(mg_electromag PUBLIC mg_base)
