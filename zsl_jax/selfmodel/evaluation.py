"""Open-loop error vs horizon, next to two baselines.

The baselines tell whether the self-model learned anything:

* ``stays``: the state stays as it is, S_{t+h} = S_t.
* ``linear``: a least-squares one-step model on the training data,
  s_{t+1} = [s_t, a_t, 1] W (normalised units), rolled out open loop.

Errors are MSE in normalised units (per dimension: relative to that
dimension's spread in the training data), at each horizon h of the open loop
started from a real S_t, over windows whose first h steps stay in one episode.
"""

from __future__ import annotations

import functools
import math
from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np

from zsl_jax import data as data_lib
from zsl_jax.selfmodel.normalizer import Normalizer

HORIZONS = (1, 10, 50, 100)


def fit_linear(dataset, normalizer: Normalizer, ridge: float = 1e-4
               ) -> jax.Array:
  """Least-squares one-step model on a dataset's tuples.

  Args:
    dataset: a :class:`zsl_jax.data.Dataset` (the training part).
    normalizer: state statistics.
    ridge: L2 penalty (keeps constant dims from making it singular).

  Returns:
    [D + A + 1, D] W with s_{t+1} ~ [s_t, a_t, 1] W, normalised units.
  """
  s, a, s1 = dataset.tuples()
  s = np.asarray(normalizer.normalize(jnp.asarray(s)), np.float64)
  s1 = np.asarray(normalizer.normalize(jnp.asarray(s1)), np.float64)
  x = np.concatenate([s, np.asarray(a, np.float64),
                      np.ones((len(s), 1))], axis=1)
  gram = x.T @ x + ridge * len(x) * np.eye(x.shape[1])
  w = np.linalg.solve(gram, x.T @ s1)
  return jnp.asarray(w, jnp.float32)


def linear_rollout(w: jax.Array, s0: jax.Array, actions: jax.Array
                   ) -> jax.Array:
  """s0 [B, D], actions [B, T, A] -> [B, T, D], normalised units."""

  def step(s, a):
    x = jnp.concatenate([s, a, jnp.ones(s.shape[:-1] + (1,))], axis=-1)
    s = x @ w
    # Keep a diverging linear model finite (its error is huge anyway).
    s = jnp.clip(s, -1e6, 1e6)
    return s, s

  _, out = jax.lax.scan(step, s0, jnp.moveaxis(actions, 1, 0))
  return jnp.moveaxis(out, 0, 1)


@functools.lru_cache(maxsize=8)
def _errors_fn(n: int):
  """Jitted masked squared-error sums of model and baselines over windows of
  n steps (cached per n; the model is an argument, so any model reuses it)."""

  @jax.jit
  def errors(model, w, obs, actions, next_obs, dones, starts):
    s0, acts, targets = data_lib.gather_windows(obs, actions, next_obs,
                                                starts, n)
    mask = data_lib.window_mask(dones, starts, n).astype(jnp.float32)
    norm = model.normalizer
    s0, targets = norm.normalize(s0), norm.normalize(targets)
    preds = {
        # An ensemble's mean prediction (a single model's own).
        'model': model.imagine_normalized(s0, acts),
        'stays': jnp.broadcast_to(s0[:, None], targets.shape),
        'linear': linear_rollout(w, s0, acts),
    }
    # Sums over windows of masked squared error: [n, D] each; counts [n].
    sums = {k: jnp.einsum('bn,bnd->nd', mask, (p - targets) ** 2)
            for k, p in preds.items()}
    if model.num_members > 1:
      # One member's error, averaged over the members: how much the mean
      # gains over the members it averages.
      members = model.imagine_members_normalized(s0, acts)  # [K, B, n, D]
      sums['members'] = jnp.einsum('bn,kbnd->nd', mask,
                                   (members - targets) ** 2) / members.shape[0]
    return sums, mask.sum(0)

  return errors


def _finite(x: float) -> float | None:
  return float(x) if math.isfinite(x) else None


def evaluate(model, dataset, *, horizons: Sequence[int] = HORIZONS,
             train=None, max_windows: int = 4096, chunk: int = 4096
             ) -> dict[str, Any]:
  """Normalised open-loop MSE vs horizon, model and baselines.

  Args:
    model: a :class:`SelfModel` or an ``EnsembleModel``.
    dataset: data to evaluate on (usually the validation part).
    horizons: open-loop steps to report; longer than the data's rows allow
      are skipped with a note.
    train: training data for the linear baseline; default the model's stored
      fit (``model.linear``), else the evaluated data itself (noted).
    max_windows: at most this many windows, evenly spread over all starts.
    chunk: windows per jitted call (bounds memory).

  Returns:
    JSON-serialisable dict: ``horizons``, ``skipped``, ``notes``,
    ``num_windows``, and for each of ``model`` (an ensemble's mean),
    ``stays``, ``linear`` and, for an ensemble, ``members`` (one member's
    error, averaged over the members):
    ``mse`` {h: overall}, ``per_dim`` {h: {sensor: mse}}, ``curve`` (overall
    MSE at steps 1..max horizon). Non-finite values are None.
  """
  notes: list[str] = []
  t_max = dataset.steps_per_env
  horizons = sorted(int(h) for h in horizons)
  kept = [h for h in horizons if 1 <= h <= t_max]
  skipped = [h for h in horizons if h not in kept]
  if skipped:
    notes.append(f'horizons {skipped} skipped: rows have only {t_max} steps')
  if not kept:
    raise ValueError(f'no horizon in {horizons} fits rows of {t_max} steps')
  n = kept[-1]
  starts = dataset.window_starts(1)  # every (env, t); trimmed below
  starts = starts[starts[:, 1] + n <= t_max]
  if len(starts) > max_windows:
    starts = starts[np.linspace(0, len(starts) - 1, max_windows).astype(int)]

  normalizer = model.normalizer
  if train is not None:
    w = fit_linear(train, normalizer)
  elif model.linear is not None:
    w = model.linear
  else:
    w = fit_linear(dataset, normalizer)
    notes.append('linear baseline fit on the evaluated data itself (no '
                 'training data given): an optimistic baseline')

  errors = _errors_fn(n)
  arrays = [jnp.asarray(x) for x in (dataset.obs, dataset.actions,
                                      dataset.next_obs, dataset.dones)]
  totals, count = None, 0.0
  for i in range(0, len(starts), chunk):
    sums, c = errors(model, w, *arrays, jnp.asarray(starts[i:i + chunk]))
    sums = jax.device_get(sums)
    totals = sums if totals is None else {
        k: totals[k] + sums[k] for k in totals}
    count = count + np.asarray(c)
  count = np.asarray(count, np.float64)
  valid = {str(h): int(count[h - 1]) for h in kept}
  empty = [h for h in kept if count[h - 1] == 0]
  if empty:
    notes.append(f'horizons {empty}: no window stays in one episode that '
                 'long (MSE reported as None)')
  # A step no window reaches has no error: NaN, written as None.
  count = np.where(count > 0, count, np.nan)

  names = list(dataset.sensor_names) or [
      f'dim_{i}' for i in range(dataset.state_size)]
  report: dict[str, Any] = {
      'robot': dataset.robot, 'horizons': kept, 'skipped': skipped,
      'notes': notes, 'num_windows': int(len(starts)),
      'windows_valid': valid,
      'units': 'MSE of normalised states (train mean/std per dimension)',
  }
  for k, tot in totals.items():
    per_step_dim = np.asarray(tot, np.float64) / count[:, None]  # [n, D]
    curve = per_step_dim.mean(axis=1)
    report[k] = {
        'mse': {str(h): _finite(curve[h - 1]) for h in kept},
        'per_dim': {str(h): {name: _finite(v) for name, v in
                             zip(names, per_step_dim[h - 1])} for h in kept},
        'curve': [_finite(v) for v in curve],
    }
  return report
