"""Reference cases and their error measures (dam break, still tank), shared by the tests and
benchmarks/accuracy.py."""
