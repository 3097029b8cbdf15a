"""mjxbal: balance and motor-skill controllers for five robots from five papers,
simulated in MuJoCo MJX and trained as pure JAX on the CPU."""
__version__ = "0.1.0"
