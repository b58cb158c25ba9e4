"""The three networks of the self-model: corrector, predictor, decoder.

As in the paper (and PreCo, which it follows): two GRUs of one size share a
hidden state. The corrector folds an observed sensor state into it, the
predictor advances it by an action, and one feed-forward decoder maps it back
to a sensor state. All inputs and outputs here are in normalised units.
"""

from __future__ import annotations

import functools
from typing import Sequence

import flax.linen as nn
import jax
import jax.numpy as jnp

from zsl_jax.selfmodel import gru_step
# Re-exported: the cell's elementwise projection lived here before.
from zsl_jax.selfmodel.gru_step import small_input_projection  # noqa: F401

GATES = ('r', 'z', 'n')


class _Affine(nn.Module):
  """The parameters of one ``nn.Dense`` (same names, inits and rng draws),
  returned instead of applied, so that a caller can concatenate several:
  (kernel [I, F], bias [F] or None)."""

  features: int
  use_bias: bool
  kernel_init: nn.initializers.Initializer
  bias_init: nn.initializers.Initializer = nn.initializers.zeros_init()

  @nn.compact
  def __call__(self, in_features: int):
    kernel = self.param('kernel', self.kernel_init,
                        (in_features, self.features))
    bias = (self.param('bias', self.bias_init, (self.features,))
            if self.use_bias else None)
    return kernel, bias


class GRUCell(nn.Module):
  """flax's ``nn.GRUCell`` with its six gate matmuls done as two.

  The same equations, parameter tree (``ir``, ``iz``, ``in`` with bias;
  ``hr``, ``hz`` without; ``hn`` with), initialisers and rng draws as
  ``nn.GRUCell``, so checkpoints of either load in the other and a seed
  gives the same initial weights. The input and recurrent kernels of the
  three gates are concatenated into ``[I, 3H]`` and ``[H, 3H]``: one GEMM
  each per step instead of three. Inside jitted code the concatenation of
  closed-over weights is constant-folded, and in a fit it is two small
  copies per step (2-3 % of a CPU fit's gradient step); what it saves is
  four kernel launches a step in the CPU's compiled program
  (``benchmarks/model_step.py`` counts them; a GPU's XLA fuses differently).
  On one H100, PPO in the model env at 4,096 envs ran no faster with it
  than with ``nn.GRUCell`` within run-to-run noise (fused / flax 1.01 +-
  0.04 on ant, 1.00 +- 0.03 on humanoid, three runs each;
  ``benchmarks/RESULTS.md``, session 46).

  With ``elementwise_inputs`` = N > 0, inputs of at most N features (an
  action: 3 for hopper, 8 for ant) are projected by
  :func:`gru_step.small_input_projection` instead of a GEMM: elementwise
  work that XLA fuses into the gates' own kernel, so the [..., 3H] input
  projection is never written to memory and read back (at 16,384 envs on a
  GPU, a GEMM with K = 3 and a 48 MB result every step). The same function
  and gradient up to float rounding.

  With ``kernel='pallas'`` the step is one Pallas kernel
  (:func:`gru_step.gru_kernel`): the gates applied to the recurrent
  product's tiles in registers, so its [..., 3H] result never goes to
  memory; the same function and derivative to float rounding. Widths the
  kernel does not tile fall back to the XLA path. On one H100 it was
  slower than XLA's step (1.3-1.4x the cell's time; session 53), so no
  default uses it.

  Attributes:
    features: H.
    elementwise_inputs: the largest input size projected elementwise; 0:
      always a GEMM.
    kernel: 'xla' or 'pallas'.
  """

  features: int
  elementwise_inputs: int = 0
  kernel: str = 'xla'

  @nn.compact
  def __call__(self, carry: jax.Array, inputs: jax.Array
               ) -> tuple[jax.Array, jax.Array]:
    """carry: [..., H], inputs: [..., I] -> (new carry, new carry)."""
    h = carry
    n_in = inputs.shape[-1]
    w_i, b_i = zip(*(_Affine(self.features, True,
                             nn.initializers.lecun_normal(),
                             name=f'i{g}')(n_in) for g in GATES))
    w_h, b_h = zip(*(_Affine(self.features, g == 'n',
                             nn.initializers.orthogonal(),
                             name=f'h{g}')(self.features) for g in GATES))
    if self.kernel not in ('xla', 'pallas'):
      raise ValueError(f"kernel must be 'xla' or 'pallas', got {self.kernel!r}")
    weights = (*w_i, *b_i, *w_h, b_h[2])
    if self.kernel == 'pallas' and gru_step.kernel_tiles(self.features):
      new_h = gru_step.gru_kernel(h, inputs, weights,
                                  elementwise_inputs=self.elementwise_inputs)
    else:
      new_h = gru_step.gru_equations(
          h, inputs, weights, elementwise_inputs=self.elementwise_inputs)
    return new_h, new_h


class Decoder(nn.Module):
  """Feed-forward hidden -> state map.

  Attributes:
    layers: hidden layer widths (ReLU).
    out_size: D.
    out_init_scale: variance scale of the output layer's init.
  """

  layers: Sequence[int]
  out_size: int
  out_init_scale: float = 0.1

  @nn.compact
  def __call__(self, h: jax.Array) -> jax.Array:
    """h: [..., H] -> [..., D]."""
    for i, width in enumerate(self.layers):
      h = nn.relu(nn.Dense(width, name=f'hidden_{i}')(h))
    # A small output init: the first predictions sit near the anchor (the
    # mean state, or the last state when predicting changes).
    return nn.Dense(self.out_size, name='out',
                    kernel_init=nn.initializers.variance_scaling(
                        self.out_init_scale, 'fan_in', 'truncated_normal'))(h)


# The largest input the default cell projects elementwise. The predictor's
# input is the action: 3 (hopper) to 8 (ant) features project that way, the
# corrector's sensor state and humanoid's 17 actions keep the GEMM. On an
# H100 and an H200 (benchmarks/model_step.py, session 52) the elementwise
# projection cut a GRU-256 model env step by 11-24 % for A = 3 to 8 and
# made humanoid's (17) 8-12 % slower: 17 broadcasts a gate fuse badly; a
# fit's step costs the same either way (benchmarks/fit_step.py).
ELEMENTWISE_INPUTS = 8

# 'fused': the fused cell, small inputs projected elementwise; 'fused_gemm':
# the same with every input a GEMM (the cell before session 52); 'flax':
# flax's own cell; 'pallas': 'fused' as one Pallas kernel a step (for a
# GPU; Pallas' interpreter elsewhere; slower than 'fused' on an H100,
# session 53). One function and one parameter tree.
GRU_CELLS = {
    'fused': functools.partial(GRUCell, elementwise_inputs=ELEMENTWISE_INPUTS),
    'fused_gemm': GRUCell, 'flax': nn.GRUCell,
    'pallas': functools.partial(GRUCell, elementwise_inputs=ELEMENTWISE_INPUTS,
                                kernel='pallas')}


class SelfModelNet(nn.Module):
  """Corrector GRU, predictor GRU and shared decoder.

  Attributes:
    hidden_size: GRU width H (both GRUs).
    decoder_layers: decoder hidden widths.
    state_size: D.
    gru: 'fused' (:class:`GRUCell` with inputs of up to
      ``ELEMENTWISE_INPUTS`` features projected elementwise), 'fused_gemm'
      (every input a GEMM), 'flax' (``nn.GRUCell``) or 'pallas' ('fused'
      as one Pallas kernel): the same function and parameters, computed
      with one or two matmuls (the predictor's action; the corrector's
      state), two, six, or one kernel.
    prior_scale: beta of a randomized prior function (Osband et al., 2018):
      a second decoder, kept at its random init, whose output times beta is
      added to the trained decoder's. 0 (default): no prior, and no
      ``prior`` params.
  """

  hidden_size: int
  decoder_layers: Sequence[int]
  state_size: int
  gru: str = 'fused'
  prior_scale: float = 0.0

  def setup(self):
    cell = GRU_CELLS[self.gru]
    self.corrector = cell(features=self.hidden_size)
    self.predictor = cell(features=self.hidden_size)
    self.decoder = Decoder(tuple(self.decoder_layers), self.state_size)
    if self.prior_scale:
      # Full-size output init: the prior is meant to be felt where the
      # trained decoder has not learnt to cancel it (off the data).
      self.prior = Decoder(tuple(self.decoder_layers), self.state_size,
                           out_init_scale=1.0)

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
    out = self.decoder(h)
    if self.prior_scale:
      # No gradient: the prior's params keep their init (their Adam updates
      # are exactly 0; make_optimizer keeps weight decay off them), and the
      # GRUs are not pushed to steer h by it either.
      out = out + self.prior_scale * jax.lax.stop_gradient(self.prior(h))
    return out

  def __call__(self, h, state, action):
    # Only for init: touches every sub-network once.
    h = self.correct(h, state)
    return self.decode(self.advance(h, action))
