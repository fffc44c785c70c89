# bodies/: car bodies, bogies, the secondary suspension, the elastic chain and modal analysis.
target_sources(maglev PRIVATE
  train.c
)
