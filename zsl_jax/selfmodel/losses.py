"""The paper's three losses, pure functions of (params, batch).

All are MSE on normalised states:

* ``recon``: the decoded corrector hidden state (from the null hidden state)
  vs the state it observed, S_t.
* ``single``: one predictor step from that hidden state vs S_{t+1}.
* ``seq``: the open-loop predictions S_{t+1..t+n} of one corrector step on
  S_t and n predictor steps, averaged over the window's valid steps.

``recon`` and ``single`` are taken at every valid step of each window (they
cost one GRU step per tuple, as ``seq`` does), so all three see the same
tuples. The total is their average.

``column_weights`` weights the state columns inside every mean (to make a
fit care more about, say, the base's velocity than the joints'); with
``per_dim`` each loss also comes per column, unweighted, which a validation
monitor over some columns reads (``FitConfig.monitor_columns``).
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from zsl_jax.selfmodel.model import (SelfModelConfig, imagine_n, observe_n,
                                     predict_n, reconstruct_n)
from zsl_jax.selfmodel.normalizer import Normalizer

Batch = dict[str, jax.Array]


def normalize_batch(normalizer: Normalizer, states0, actions, targets, mask
                    ) -> Batch:
  """A batch of windows in the form the losses take.

  Args:
    normalizer: state statistics.
    states0: [B, D] raw S_t.
    actions: [B, n, A] A_t..A_{t+n-1}.
    targets: [B, n, D] raw S_{t+1}..S_{t+n}.
    mask: [B, n] bool, step valid (before or at the first episode end).

  Returns:
    dict with normalised ``states0``, ``targets``, and ``actions``, ``mask``
    (float32).
  """
  return {'states0': normalizer.normalize(states0),
          'actions': actions.astype(jnp.float32),
          'targets': normalizer.normalize(targets),
          'mask': mask.astype(jnp.float32)}


def _masked_mean(err: jax.Array, mask: jax.Array,
                 weights: jax.Array | None = None) -> jax.Array:
  """err [B, n, D], mask [B, n], weights [D] (mean 1) or None -> mean over
  valid steps and (weighted) dims."""
  if weights is not None:
    err = err * weights
  per_step = jnp.mean(err, axis=-1)
  return jnp.sum(per_step * mask) / jnp.maximum(jnp.sum(mask), 1.0)


def _masked_mean_per_dim(err: jax.Array, mask: jax.Array) -> jax.Array:
  """err [B, n, D], mask [B, n] -> [D]: each column's mean over valid
  steps (their mean is :func:`_masked_mean`'s)."""
  return (jnp.sum(err * mask[..., None], axis=(0, 1)) /
          jnp.maximum(jnp.sum(mask), 1.0))


def normalized_weights(weights) -> np.ndarray:
  """Column weights [D] scaled to mean 1, so that weighting columns moves
  the loss between them without changing its scale (grad clipping and the
  learning rate keep their meaning). Host-side: the weights are static."""
  w = np.asarray(weights, np.float64)
  return w / w.mean()


def selfmodel_loss(params, batch: Batch, *, config: SelfModelConfig,
                   normalizer: Normalizer,
                   column_weights: jax.Array | None = None,
                   per_dim: bool = False
                   ) -> tuple[jax.Array, dict[str, Any]]:
  """Average of L_recon, L_single and L_seq.

  Args:
    params: network params.
    batch: from :func:`normalize_batch`: states0 [B, D], actions [B, n, A],
      targets [B, n, D], mask [B, n].
    config: model config (static).
    normalizer: statistics (the change scale when predicting changes).
    column_weights: [D] weights of the state columns in every loss (see
      :func:`normalized_weights`); None: all 1.
    per_dim: also return each loss per column (unweighted).

  Returns:
    (total loss, metrics dict of scalars: loss, recon, single, seq; with
    ``per_dim`` also ``recon_per_dim``, ``single_per_dim``, ``seq_per_dim``
    and ``loss_per_dim``, each [D]).
  """
  s0, actions = batch['states0'], batch['actions']
  targets, mask = batch['targets'], batch['mask']
  # S_t at every step of the window: S_t, then the targets S_{t+1}.. shifted.
  # A valid step's input state is still in its episode (no end before it).
  inputs = jnp.concatenate([s0[:, None], targets[:, :-1]], axis=1)

  # One corrector step from the null hidden state at every step: [B, n, ...].
  b, n = inputs.shape[:2]
  h0 = {'gru': jnp.zeros((b, n, config.hidden_size), jnp.float32),
        'state': jnp.zeros((b, n, config.state_size), jnp.float32)}
  h = observe_n(config, params, h0, inputs)
  recon = reconstruct_n(config, params, normalizer, h)
  _, single = predict_n(config, params, normalizer, h, actions)
  # Open loop over the window (a lax.scan inside imagine_n).
  preds = imagine_n(config, params, normalizer, s0, actions)
  errs = {'recon': (recon - inputs) ** 2, 'single': (single - targets) ** 2,
          'seq': (preds - targets) ** 2}
  metrics = {k: _masked_mean(e, mask, column_weights) for k, e in errs.items()}
  loss = (metrics['recon'] + metrics['single'] + metrics['seq']) / 3.0
  metrics['loss'] = loss
  if per_dim:
    dims = {f'{k}_per_dim': _masked_mean_per_dim(e, mask)
            for k, e in errs.items()}
    dims['loss_per_dim'] = (dims['recon_per_dim'] + dims['single_per_dim'] +
                            dims['seq_per_dim']) / 3.0
    metrics.update(dims)
  return loss, metrics
