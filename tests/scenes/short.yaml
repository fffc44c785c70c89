# A short run of the demo scene for the CLI tests.
extends: ../../scenes/demo.yaml
name: short
simulation: {duration: 0.5, settle: 0.2}
