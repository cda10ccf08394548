"""What is not training: the walk, the demo, the foot calibration, the benchmarks and the INS
test stand."""
