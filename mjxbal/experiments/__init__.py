"""Experiments that reproduce (or refute) each paper's figures: `python -m
mjxbal.experiments ROBOT`."""
