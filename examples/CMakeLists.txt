# examples/: small programs that use maglev's pieces as ODE plugins, without scene files.
add_executable(beam_bare beam_bare.c)
target_link_libraries(beam_bare PRIVATE mg_bodies)
add_executable(em_bogie em_bogie.c)
target_link_libraries(em_bogie PRIVATE mg_electromag)
