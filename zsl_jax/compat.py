"""Compatibility shims for brax 0.14.2 on current jax.

brax 0.14.2's trainers (``brax.training.agents.ppo.train`` and
``brax.training.pmap``) call ``jax.device_put_replicated``, which jax 0.10
removed (brax issue #671). :func:`install` puts back a replacement built on
``NamedSharding``: each leaf is stacked once per device along a new leading
axis and sharded over a one-dimensional mesh of those devices, which is what
``pmap`` expects of its replicated inputs. It is installed on ``import
zsl_jax`` and only where jax lacks the function, so it never shadows the real
one.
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


def install() -> bool:
  """Installs the shim where jax lacks it; returns True if it was installed."""
  if hasattr(jax, 'device_put_replicated'):
    return False
  jax.device_put_replicated = device_put_replicated
  return True
