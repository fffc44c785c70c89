# electromag/: guideway geometry and coil layout, mutual inductances, circuits, EM forces.
target_sources(maglev PRIVATE
  guideway.c
)
