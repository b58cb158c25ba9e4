"""The three networks of the self-model: corrector, predictor, decoder.

As in the paper (and PreCo, which it follows): two GRUs of one size share a
hidden state. The corrector folds an observed sensor state into it, the
predictor advances it by an action, and one feed-forward decoder maps it back
to a sensor state. All inputs and outputs here are in normalised units.
"""

from __future__ import annotations

from typing import Sequence

import flax.linen as nn
import jax


class Decoder(nn.Module):
  """Feed-forward hidden -> state map.

  Attributes:
    layers: hidden layer widths (ReLU).
    out_size: D.
  """

  layers: Sequence[int]
  out_size: int

  @nn.compact
  def __call__(self, h: jax.Array) -> jax.Array:
    """h: [..., H] -> [..., D]."""
    for i, width in enumerate(self.layers):
      h = nn.relu(nn.Dense(width, name=f'hidden_{i}')(h))
    # A small output init: the first predictions sit near the anchor (the
    # mean state, or the last state when predicting changes).
    return nn.Dense(self.out_size, name='out',
                    kernel_init=nn.initializers.variance_scaling(
                        0.1, 'fan_in', 'truncated_normal'))(h)


class SelfModelNet(nn.Module):
  """Corrector GRU, predictor GRU and shared decoder.

  Attributes:
    hidden_size: GRU width H (both GRUs).
    decoder_layers: decoder hidden widths.
    state_size: D.
  """

  hidden_size: int
  decoder_layers: Sequence[int]
  state_size: int

  def setup(self):
    self.corrector = nn.GRUCell(features=self.hidden_size)
    self.predictor = nn.GRUCell(features=self.hidden_size)
    self.decoder = Decoder(tuple(self.decoder_layers), self.state_size)

  def correct(self, h: jax.Array, state: jax.Array) -> jax.Array:
    """Folds an observation in. h: [..., H], state: [..., D] -> [..., H]."""
    h, _ = self.corrector(h, state)
    return h

  def advance(self, h: jax.Array, action: jax.Array) -> jax.Array:
    """Advances by one action. h: [..., H], action: [..., A] -> [..., H]."""
    h, _ = self.predictor(h, action)
    return h

  def decode(self, h: jax.Array) -> jax.Array:
    """h: [..., H] -> [..., D]."""
    return self.decoder(h)

  def __call__(self, h, state, action):
    # Only for init: touches every sub-network once.
    h = self.correct(h, state)
    return self.decode(self.advance(h, action))
