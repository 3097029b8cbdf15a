"""The impulse sweep's command line: `python -m mjxbal.sweep --robot NAME` (see `cli`)."""
