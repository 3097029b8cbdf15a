"""The `ars` humanoid (SPEC section 1): `env` (the push-recovery env), `balance` (the
fixed lower-body standing controller), `layout` (its observation and action layout,
JAX-free). Importing the package imports nothing heavy."""
