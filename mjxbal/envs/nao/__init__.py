"""The `nao` humanoid on rounded soles (SPEC section 2): `env` (the arms-only balance
env), `sole` (the rounded sole's profile). Importing the package imports nothing heavy."""
