"""The `arm`, a backdrivable 3-DOF arm (SPEC section 4): `hammer` (striking a nail in a
velocity window; the arm's geometry) and `whiteboard` (erasing a vertical board).
Importing the package imports nothing heavy."""
