"""The `darwin` kid-size humanoid on slopes (SPEC section 3): `env` (the walking env with
the learner's pitch offset), `gait` (the coupled-oscillator gait), `model` (the robot's
sensors and joints), `terrain` (the tilting board and ramps). Importing the package
imports nothing heavy."""
