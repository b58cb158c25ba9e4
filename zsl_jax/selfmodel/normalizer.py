"""Per-dimension state statistics, fitted on the training data.

Every loss and every error the self-model reports is in these normalised
units, so that dimensions of very different scale (a joint angle in radians,
a foot velocity in m/s) weigh alike.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct


@struct.dataclass
class Normalizer:
  """State normaliser: ``(s - mean) / std``.

  Attributes:
    mean: [D] state mean on the training data.
    std: [D] state std, floored (a constant dimension would divide by 0).
    delta_std: [D] std of the one-step change ``s_{t+1} - s_t`` in
      normalised units, floored; the output scale when the model predicts
      changes of state.
  """

  mean: jax.Array
  std: jax.Array
  delta_std: jax.Array

  @classmethod
  def fit(cls, obs: np.ndarray, next_obs: np.ndarray,
          std_floor: float = 1e-3, delta_std_floor: float = 1e-3
          ) -> 'Normalizer':
    """Statistics of the training tuples.

    Args:
      obs: [..., D] states S_t.
      next_obs: [..., D] states S_{t+1} (same shape).
      std_floor: smallest std, in raw units.
      delta_std_floor: smallest change std, in normalised units.

    Returns:
      The normaliser (float32).
    """
    d = obs.shape[-1]
    s = np.asarray(obs, np.float64).reshape(-1, d)
    s1 = np.asarray(next_obs, np.float64).reshape(-1, d)
    both = np.concatenate([s, s1], axis=0)
    mean = both.mean(axis=0)
    std = np.maximum(both.std(axis=0), std_floor)
    delta = (s1 - s) / std
    delta_std = np.maximum(delta.std(axis=0), delta_std_floor)
    return cls(mean=jnp.asarray(mean, jnp.float32),
               std=jnp.asarray(std, jnp.float32),
               delta_std=jnp.asarray(delta_std, jnp.float32))

  @classmethod
  def identity(cls, state_size: int) -> 'Normalizer':
    """A normaliser that changes nothing (for random-init models)."""
    ones = jnp.ones((state_size,), jnp.float32)
    return cls(mean=jnp.zeros((state_size,), jnp.float32), std=ones,
               delta_std=ones)

  def normalize(self, state: jax.Array) -> jax.Array:
    """[..., D] raw -> [..., D] normalised."""
    return (state - self.mean) / self.std

  def denormalize(self, state: jax.Array) -> jax.Array:
    """[..., D] normalised -> [..., D] raw."""
    return state * self.std + self.mean
