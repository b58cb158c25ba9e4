"""Compatibility shims for brax 0.14.2 on current jax.

brax 0.14.2's trainers (``brax.training.agents.ppo.train`` and
``brax.training.pmap``) call ``jax.device_put_replicated``, which jax 0.10
removed (brax issue #671). :func:`install` puts back a replacement built on
``NamedSharding``: each leaf is stacked once per device along a new leading
axis and sharded over a one-dimensional mesh of those devices, which is what
``pmap`` expects of its replicated inputs. It is installed on ``import
zsl_jax`` and only where jax lacks the function, so it never shadows the real
one.

:func:`install_steady_evaluator` is a second, optional patch, applied by
``train_policy``: brax's ``Evaluator`` jits its evaluation rollout and
compiled it twice per PPO run, since the first call's inputs differ from the
later ones' in two ways that do not change the program (a donated state on
one device against the mesh brax's policy parameters carry; a weakly typed
normaliser constant in the first parameters only). It puts both in their
steady form before each evaluation, so the rollout compiles once.
"""

from __future__ import annotations

from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

# The mesh axis of the replicated arrays: the name brax's trainers give
# their pmap axis, so that a replicated input and a pmap output carry one
# sharding. Under another name a jitted consumer of both compiles once more:
# brax's evaluator compiled a third program, 17 s more per real-MJX PPO run
# on a CPU (ppo_speed.py --tiny --envs real: 133 s, 109 s with 'i').
PMAP_AXIS = 'i'


def device_put_replicated(x: Any, devices: Sequence[jax.Device]) -> Any:
  """Replicates every leaf of ``x`` onto ``devices`` along a new axis 0.

  Args:
    x: a pytree of arrays.
    devices: the devices to replicate onto.

  Returns:
    The pytree with each leaf of shape ``[len(devices), *leaf.shape]``, row
    ``i`` living on ``devices[i]``.
  """
  devices = list(devices)
  if not devices:
    raise ValueError('device_put_replicated needs at least one device')
  sharding = NamedSharding(Mesh(np.array(devices), (PMAP_AXIS,)),
                           PartitionSpec(PMAP_AXIS))

  def put(leaf):
    leaf = jnp.asarray(leaf)
    stacked = jnp.broadcast_to(leaf[None], (len(devices),) + leaf.shape)
    return jax.device_put(stacked, sharding)

  return jax.tree_util.tree_map(put, x)


def _steady_inputs(state: Any, policy_params: Any) -> tuple[Any, Any]:
  """The evaluator's inputs in the form they take from the second call on.

  Args:
    state: the donated eval env state (a pytree of arrays).
    policy_params: (normaliser params, policy params), as brax passes them.

  Returns:
    (state, policy_params): the state on the replicated sharding of the
    parameters' mesh where they carry one; every parameter leaf strongly
    typed (brax's first normaliser has a weakly typed ``std_eps``).
  """
  policy_params = jax.tree_util.tree_map(
      lambda x: jnp.asarray(x, dtype=jnp.result_type(x)), policy_params)
  leaves = jax.tree_util.tree_leaves(policy_params)
  sharding = getattr(leaves[0], 'sharding', None) if leaves else None
  if isinstance(sharding, NamedSharding):
    state = jax.device_put(state, NamedSharding(sharding.mesh,
                                                PartitionSpec()))
  return state, policy_params


def install_steady_evaluator() -> bool:
  """Makes brax's evaluator compile its rollout once per PPO run.

  Wraps ``brax.training.acting.Evaluator.run_evaluation`` (idempotent).
  Measured on a 2-core CPU: the evaluation rollout of a tiny PPO run
  compiled twice before, once after; the time it saves is one compile of
  the eval env's episode (about 15 s for an MJX robot on that CPU).

  Returns:
    True if it was installed now, False if it already was.
  """
  from brax.training import acting
  run = acting.Evaluator.run_evaluation
  if getattr(run, '_zsl_steady', False):
    return False

  def run_evaluation(self, policy_params, *args, **kwargs):
    self._eval_state_to_donate, policy_params = _steady_inputs(
        self._eval_state_to_donate, policy_params)
    return run(self, policy_params, *args, **kwargs)

  run_evaluation._zsl_steady = True
  run_evaluation.__wrapped__ = run
  run_evaluation.__doc__ = run.__doc__
  acting.Evaluator.run_evaluation = run_evaluation
  return True


def install() -> bool:
  """Installs the shim where jax lacks it; returns True if it was installed."""
  if hasattr(jax, 'device_put_replicated'):
    return False
  jax.device_put_replicated = device_put_replicated
  return True
