# bench/: benchmark programs printing time per step (never asserted in tests).
add_executable(em_bench em_bench.c)
target_link_libraries(em_bench PRIVATE mg_electromag)
