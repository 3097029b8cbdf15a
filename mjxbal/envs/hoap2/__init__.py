"""The `hoap2` free-standing humanoid taught by hand (SPEC section 5): `env` (stand,
teach and reproduce), `model` (the robot's bodies, sensors and ZMP), `balance` (the lower
body's ankle and hip strategies), `arm` (the arm's controllers and the board's frame).
Importing the package imports nothing heavy."""
