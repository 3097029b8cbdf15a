"""`python -m mjxbal.render`: a clip of one push, two controllers side by side."""
