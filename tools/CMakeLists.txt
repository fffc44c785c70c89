# tools/: developer programs (none built yet).
