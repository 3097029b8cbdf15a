"""Jittable loops that wire an env (`envs.contract.Env`) to a learner or a controller.

- `rollout`: one episode of any policy, the one trace type every evaluation returns;
- `qlearning`: many envs learning one Q-table, and its greedy evaluation;
- `dqn`: a whole DQN run as one scan, in resumable segments, vmapped over groups of runs;
- `batched.jit_vmap(env.step)`: `jax.jit(jax.vmap(env.step))` (or `reset`) that the next
  run of the script loads instead of tracing.

Each training loop has the same shape: `*_start` (or `train_init`) builds a carry,
`*_segment` advances it (one compiled program, run as often as needed, checkpointable
in between), a result function reads it out."""
from mjxbal.loops import batched, dqn, qlearning, rollout
from mjxbal.loops.batched import jit_vmap
from mjxbal.loops.rollout import Policy, Trace

__all__ = ["Policy", "Trace", "batched", "dqn", "jit_vmap", "qlearning", "rollout"]
