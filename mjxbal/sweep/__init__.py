"""The impulse sweep: `python -m mjxbal.sweep --robot NAME` (see `cli`)."""
