# engine/: scene loading, model, world and stepping, outputs, and the `maglev` command-line tool.
target_sources(maglev PRIVATE
  base.c
  yamltree.c
  scene.c
  schema.c
  model.c
  world.c
  run.c
  csv.c
)

# The command-line tool uses the library through its public headers only.
add_executable(maglev_cli
  main.c
  cmd_run.c
)
set_target_properties(maglev_cli PROPERTIES OUTPUT_NAME maglev)
target_link_libraries(maglev_cli PRIVATE maglev)
