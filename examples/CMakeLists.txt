# examples/: small programs that use maglev's pieces as ODE plugins, without scene files.
