# engine/: scene loading, model, world and stepping, outputs, and the `maglev` command-line tool.
mg_area_library(mg_base base.c)

# Signal processing and ride comfort (spectra, weighting, plots): no ODE state involved.
mg_area_library(mg_signal
  spectrum.c comfort.c json.c runio.c plot.c
)
target_link_libraries(mg_signal PUBLIC mg_base PkgConfig::FFTW)

mg_area_library(mg_engine
  yamltree.c
  schema.c
  scene.c
  model.c
  world.c
  run.c
  record.c
)
target_link_libraries(mg_engine PUBLIC mg_base mg_electromag mg_bodies mg_signal PkgConfig::YAML
                                       PkgConfig::HDF5)
if(OpenMP_C_FOUND)
  target_link_libraries(mg_engine PUBLIC OpenMP::OpenMP_C)
endif()
target_link_libraries(maglev INTERFACE mg_engine mg_signal mg_bodies mg_electromag mg_base)

# The command-line tool uses the library through its public headers only.
add_executable(maglev_cli
  main.c
  cli.c
  cmd_run.c
  cmd_bench.c
  cmd_spectrum.c cmd_compare.c
  cmd_modes.c cmd_calibrate.c
  cmd_emcurve.c
)
set_target_properties(maglev_cli PROPERTIES OUTPUT_NAME maglev)
# `maglev bench` finds the shipped scenes in the source tree when not run from it.
target_compile_definitions(maglev_cli PRIVATE MG_SOURCE_SCENES="${CMAKE_SOURCE_DIR}/scenes")
target_link_libraries(maglev_cli PRIVATE maglev)
# Recorded runs: replay everywhere; rendering only with the optional renderer (MG_HAVE_RENDER).
target_sources(maglev_cli PRIVATE cmd_replay.c cmd_render.c)
if(MG_BUILD_RENDER)
  target_sources(maglev_cli PRIVATE draw.c)
  target_link_libraries(maglev_cli PRIVATE mg_render)
  target_compile_definitions(maglev_cli PRIVATE MG_HAVE_RENDER=1)
endif()
