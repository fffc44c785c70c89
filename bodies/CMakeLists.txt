# bodies/: car bodies, bogies, the secondary suspension, the elastic chain and modal analysis.
mg_area_library(mg_bodies
  bodies_placeholder.c
)
target_link_libraries(mg_bodies PUBLIC mg_base PkgConfig::LAPACKE)
