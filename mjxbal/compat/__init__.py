"""mjxbal envs for the field's own trainers.

- `compat.brax.BraxEnv(env, task_fn)`: a brax `Env`, which brax's `ppo.train` and
  `sac.train` take unchanged (their own wrappers included);
- `compat.gymnax.GymnaxEnv(env, task_fn)`: a gymnax `Environment` (spaces, `EnvParams`
  with the task), for PureJaxRL-style algorithms such as `compat.ppo`;
- `compat.episodes`: what both share: a fresh episode (a new task from `task_fn` and a
  new key) at every reset, continuous actions in [-1, 1] mapped onto the env's action
  spec, and mjxbal's flags reported as flags.

brax and gymnax are optional: `pip install -e ".[compat]"` (the lock pins them). Import
`mjxbal.compat.brax` or `mjxbal.compat.gymnax` where they are wanted; this package
imports neither."""
