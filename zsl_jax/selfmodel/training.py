"""Fitting the self-model to random-rollout data.

One jitted function runs a whole epoch: a ``lax.scan`` over minibatches of
windows gathered on device from the resident dataset, Adam with global-norm
gradient clipping. After every epoch: validation on the held-out rows, best
params kept, early stopping on a plateau, and (with ``out_dir``) an orbax
checkpoint that a later ``fit`` resumes from. Each epoch's randomness is
``fold_in(seed, epoch)``, so a resumed fit ends exactly where an uninterrupted
one of the same seed does.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import warnings
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np
import optax

from zsl_jax import data as data_lib
from zsl_jax import sharding as sharding_lib
from zsl_jax.selfmodel import checkpoints
from zsl_jax.selfmodel.evaluation import fit_linear
from zsl_jax.selfmodel.losses import (normalize_batch, normalized_weights,
                                      selfmodel_loss)
from zsl_jax.selfmodel.model import SelfModel, SelfModelConfig, init_params
from zsl_jax.selfmodel.normalizer import Normalizer

_METRICS = ('loss', 'recon', 'single', 'seq')
_SCHEDULES = ('constant', 'cosine')
KEEP = ('best', 'last')  # FitConfig.keep
MONITORS = _METRICS  # FitConfig.monitor


@dataclasses.dataclass(frozen=True)
class FitConfig:
  """How to fit. Defaults are sized for a GPU and 100,000 tuples.

  Attributes:
    seq_len: n, open-loop window of L_seq (the paper: 100).
    batch_size: windows per minibatch.
    learning_rate: Adam step size (the peak, with a schedule).
    lr_schedule: 'constant', or 'cosine': the step size decays along a
      cosine from ``learning_rate`` to ``lr_final_fraction`` of it over
      ``max_epochs`` epochs.
    lr_final_fraction: the cosine schedule's last step size, relative.
    weight_decay: decoupled weight decay (AdamW) per step; 0 is plain Adam.
    max_epochs: at most this many epochs.
    patience: stop after this many epochs without a validation improvement.
    min_delta: relative improvement that counts (``val < best * (1 - d)``).
    grad_clip: global gradient-norm clip.
    seed: init and sampling seed.
    windows_per_epoch: windows drawn per epoch (without replacement while
      the data has that many starts); rounded down to whole minibatches.
    val_windows: at most this many validation windows (evenly spread).
    val_batch_size: validation windows per evaluation chunk.
    monitor: validation metric for best params and early stopping
      ('seq' open-loop, 'single', 'recon' or 'loss').
    std_floor: normaliser std floor, raw units.
    column_weights: ``((sensor name, weight), ...)``: those state columns
      weigh this much in the training losses (every other column 1; the
      weights are scaled to mean 1, so the loss keeps its scale). E.g.
      ``(('vel_x', 5.0),)`` for a walk reward's column; the name ``'base'``
      stands for every column but the joints' (``qpos:``, ``qvel:``),
      ``'joints'`` for those; later pairs override earlier ones. Validation
      metrics and the monitor stay unweighted (name the columns in
      ``monitor_columns`` to pick the epoch on them). Empty (default): all
      columns alike, as the paper.
    monitor_columns: sensor names (or ``'base'``, ``'joints'``): the monitor
      is the mean of its metric over only these columns (e.g. the paper's,
      when extra sensors are fed in as inputs whose own prediction should
      not pick the epoch). Empty (default): every column.
    keep: which weights the fit returns and saves as its model: ``'best'``
      (default), each member's best epoch on the monitor (early stopping,
      as the paper); ``'last'``, the epoch the fit stopped at (every member
      alike; it still stops on the monitor's patience). Where the monitor
      is nearly flat (halfcheetah's 100-step open loop) 'best' can keep a
      member at its first epoch; session 69 (benchmarks/RESULTS.md) found
      such members stopping PPO's walk in a penalised ensemble and the same
      fits at their last epoch walking. May change when a fit resumes (it
      does not change the training), so a finished fit gives its other
      weights without a refit.
  """

  seq_len: int = 100
  batch_size: int = 256
  learning_rate: float = 1e-3
  lr_schedule: str = 'constant'
  lr_final_fraction: float = 0.01
  weight_decay: float = 0.0
  max_epochs: int = 200
  patience: int = 10
  min_delta: float = 1e-3
  grad_clip: float = 1.0
  seed: int = 0
  windows_per_epoch: int = 25_600
  val_windows: int = 4096
  val_batch_size: int = 1024
  monitor: str = 'seq'
  std_floor: float = 1e-3
  column_weights: tuple[tuple[str, float], ...] = ()
  monitor_columns: tuple[str, ...] = ()
  keep: str = 'best'

  def __post_init__(self):
    # Lists from JSON or a user become tuples: the config stays hashable.
    object.__setattr__(self, 'column_weights', tuple(
        (str(n), float(w)) for n, w in self.column_weights))
    object.__setattr__(self, 'monitor_columns',
                       tuple(str(n) for n in self.monitor_columns))
    names = [n for n, _ in self.column_weights]
    if len(set(names)) != len(names):
      raise ValueError(f'column_weights names a column twice: {names}')
    if any(not (w >= 0 and math.isfinite(w)) for _, w in self.column_weights):
      raise ValueError('column_weights must be finite and >= 0, got '
                       f'{self.column_weights}')
    if len(set(self.monitor_columns)) != len(self.monitor_columns):
      raise ValueError('monitor_columns names a column twice: '
                       f'{self.monitor_columns}')
    for k in ('seq_len', 'batch_size', 'max_epochs', 'windows_per_epoch',
              'val_windows', 'val_batch_size'):
      if int(getattr(self, k)) < 1:
        raise ValueError(f'{k} must be positive, got {getattr(self, k)}')
    if self.patience < 1:
      raise ValueError(f'patience must be positive, got {self.patience}')
    if not self.learning_rate > 0:
      raise ValueError(f'learning_rate must be positive, got '
                       f'{self.learning_rate}')
    if self.lr_schedule not in _SCHEDULES:
      raise ValueError(f'lr_schedule must be one of {_SCHEDULES}, got '
                       f'{self.lr_schedule!r}')
    if not 0 < self.lr_final_fraction <= 1:
      raise ValueError('lr_final_fraction must be in (0, 1], got '
                       f'{self.lr_final_fraction}')
    if self.weight_decay < 0:
      raise ValueError(f'weight_decay must be >= 0, got {self.weight_decay}')
    if self.monitor not in _METRICS:
      raise ValueError(f'monitor must be one of {_METRICS}, got '
                       f'{self.monitor!r}')
    if self.keep not in KEEP:
      raise ValueError(f'keep must be one of {KEEP}, got {self.keep!r}')

  @property
  def num_batches(self) -> int:
    return max(1, self.windows_per_epoch // self.batch_size)

  def to_dict(self) -> dict[str, Any]:
    d = dataclasses.asdict(self)
    # As JSON gives them back, so a record compares equal to its config.
    d['column_weights'] = [[n, w] for n, w in self.column_weights]
    d['monitor_columns'] = list(self.monitor_columns)
    return d

  def weights_for(self, sensor_names) -> tuple[float, ...] | None:
    """The column weights over ``sensor_names`` (mean 1), or None where
    every column weighs alike.

    Raises:
      ValueError: a weighted name is not one of the data's sensors, or every
        weight is 0.
    """
    if not self.column_weights:
      return None
    names = list(sensor_names)
    w = np.ones(len(names))
    for n, v in self.column_weights:
      w[_columns(names, n, 'column_weights')] = v
    if not w.sum() > 0:
      raise ValueError('column_weights leave every column at weight 0')
    return tuple(float(x) for x in normalized_weights(w))

  def monitor_index(self, sensor_names) -> np.ndarray | None:
    """Indices of ``monitor_columns`` in ``sensor_names``, or None (all).

    Raises:
      ValueError: a name is not one of the data's sensors.
    """
    if not self.monitor_columns:
      return None
    names = list(sensor_names)
    idx = [i for n in self.monitor_columns
           for i in _columns(names, n, 'monitor_columns')]
    return np.array(sorted(set(idx)))

  @classmethod
  def from_dict(cls, d: dict[str, Any]) -> 'FitConfig':
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in d.items() if k in names})


JOINT_PREFIXES = ('qpos:', 'qvel:')


def _columns(names: list[str], name: str, field: str) -> list[int]:
  """The indices ``name`` means: a sensor's, or a group's ('base': all but
  the joints' columns; 'joints')."""
  if name in ('base', 'joints') and name not in names:
    joint = [n.startswith(JOINT_PREFIXES) for n in names]
    return [i for i, j in enumerate(joint) if j == (name == 'joints')]
  if name not in names:
    raise ValueError(f'{field}: {name!r} is not a sensor of this data '
                     f'({", ".join(names)}; or base, joints)')
  return [names.index(name)]


def monitor_scores(metrics: dict[str, Any], fit_config: FitConfig,
                   sensor_names) -> np.ndarray:
  """The validation monitor of an evaluation's metrics: [1] for one model,
  [K] for an ensemble's (whose metrics have a leading member axis).

  Args:
    metrics: from :func:`make_eval_fn`'s function (host arrays).
    fit_config: its ``monitor`` and ``monitor_columns``.
    sensor_names: the data's columns.
  """
  idx = fit_config.monitor_index(sensor_names)
  if idx is None:
    v = np.asarray(metrics[fit_config.monitor], np.float64)
  else:
    per_dim = np.asarray(metrics[f'{fit_config.monitor}_per_dim'], np.float64)
    v = per_dim[..., idx].mean(axis=-1)
  return np.atleast_1d(v)


# Fields that may change when a fit resumes: they do not change what the
# epochs already run computed (a lower learning rate or tighter clip is the
# way on after a divergence). Resuming with the same settings is bit exact.
# (With the cosine schedule, a new max_epochs stretches the rest of it.)
# ``keep`` only picks which of the saved weights the fit returns.
_RESUMABLE = ('max_epochs', 'patience', 'learning_rate', 'grad_clip', 'keep')


def _trainable_mask(params):
  """True for every param leaf but a randomized prior's (``params['prior']``,
  at any depth: an ensemble's params have the same tree)."""
  def trainable(path, _):
    return not any(getattr(k, 'key', None) == 'prior' for k in path)
  return jax.tree_util.tree_map_with_path(trainable, params)


def make_optimizer(fit_config: FitConfig) -> optax.GradientTransformation:
  """Global-norm clipping, then Adam (AdamW with weight decay)."""
  lr = fit_config.learning_rate
  if fit_config.lr_schedule == 'cosine':
    lr = optax.cosine_decay_schedule(
        lr, fit_config.max_epochs * fit_config.num_batches,
        alpha=fit_config.lr_final_fraction)
  if fit_config.weight_decay:
    # A randomized prior's params stay at their init: no decay on them.
    opt = optax.adamw(lr, weight_decay=fit_config.weight_decay,
                      mask=_trainable_mask)
  else:
    opt = optax.adam(lr)
  return optax.chain(optax.clip_by_global_norm(fit_config.grad_clip), opt)


def initial_state(config: SelfModelConfig, fit_config: FitConfig,
                  normalizer: Normalizer | None = None,
                  linear: jax.Array | None = None) -> dict[str, Any]:
  """The training state at epoch 0 (also the restore template)."""
  base = jax.random.PRNGKey(fit_config.seed)
  params = init_params(config, jax.random.fold_in(base, 0x5E1F))
  d, a = config.state_size, config.action_size
  return {
      'params': params,
      'opt_state': make_optimizer(fit_config).init(params),
      'best_params': params,
      'normalizer': normalizer or Normalizer.identity(d),
      'linear': (jnp.zeros((d + a + 1, d), jnp.float32)
                 if linear is None else linear),
      'rng': base,
  }


def all_starts(dataset, n: int) -> np.ndarray:
  """Every (env, t) with t + n <= T: [M, 2] int32.

  Windows may run past an episode's end; the loss masks those steps.
  """
  e, t = dataset.dones.shape
  if n > t:
    return np.zeros((0, 2), np.int32)
  env_idx, t_idx = np.meshgrid(np.arange(e), np.arange(t - n + 1),
                               indexing='ij')
  return np.stack([env_idx.ravel(), t_idx.ravel()], 1).astype(np.int32)


def _windows_batch(arrays, starts, n, normalizer):
  obs, actions, next_obs, dones = arrays
  s0, acts, targets = data_lib.gather_windows(obs, actions, next_obs, starts,
                                              n)
  mask = data_lib.window_mask(dones, starts, n)
  return normalize_batch(normalizer, s0, acts, targets, mask)


# What make_optimizer reads; the cosine schedule's length reads the second.
_OPT_FIELDS = ('learning_rate', 'grad_clip', 'lr_schedule', 'weight_decay')
_SCHEDULE_FIELDS = ('lr_final_fraction', 'max_epochs', 'windows_per_epoch',
                    'batch_size')


def make_epoch_fn(config: SelfModelConfig, fit_config: FitConfig,
                  data_parallel: bool = True):
  """A jitted function running one epoch (cached: fits of the same sizes,
  e.g. a resumed one, reuse the compiled function).

  Args:
    config: model sizes.
    fit_config: fit settings (only those the epoch reads key the cache).
    data_parallel: split minibatches over the local devices where the batch
      divides by their count; False keeps one device (an ensemble fit vmaps
      this function over its members).

  Returns:
    ``fn(params, opt_state, normalizer, arrays, starts, key) ->
    (params, opt_state, metrics)``; ``arrays`` = (obs, actions, next_obs,
    dones) on device, ``starts`` [M, 2]; metrics are epoch means, plus
    ``finite`` (every minibatch loss was finite) and ``grad_norm``.
  """
  # Several local devices and a batch that splits over them: data parallel
  # (params replicated, each minibatch's windows split over 'data', XLA
  # averages the gradients); otherwise one device, as before.
  mesh = (sharding_lib.mesh_for(fit_config.batch_size) if data_parallel
          else None)
  # Only what the optimiser reads keys the cache (with seq_len and batch),
  # so a resumed fit with another max_epochs reuses the compiled epoch
  # unless a cosine schedule stretches with it.
  names = _OPT_FIELDS + (_SCHEDULE_FIELDS if fit_config.lr_schedule ==
                         'cosine' else ())
  opt_fields = {k: getattr(fit_config, k) for k in names}
  return _epoch_fn(config, fit_config.seq_len, fit_config.batch_size,
                   fit_config.num_batches, tuple(sorted(opt_fields.items())),
                   mesh, fit_config.weights_for(config.sensor_names))


@functools.lru_cache(maxsize=16)
def _epoch_fn(config, n, b, num_batches, opt_fields, mesh=None,
              weights: tuple[float, ...] | None = None):
  opt = make_optimizer(FitConfig(**dict(opt_fields)))
  column_weights = None if weights is None else jnp.asarray(weights,
                                                            jnp.float32)

  def loss_fn(params, batch, normalizer):
    return selfmodel_loss(params, batch, config=config, normalizer=normalizer,
                          column_weights=column_weights)

  @jax.jit
  def run_epoch(params, opt_state, normalizer, arrays, starts, key):
    m = starts.shape[0]
    total = num_batches * b
    if total <= m:
      idx = jax.random.permutation(key, m)[:total]
    else:  # fewer starts than windows wanted: draw with replacement
      idx = jax.random.randint(key, (total,), 0, m)
    idx = idx.reshape(num_batches, b)

    def step(carry, batch_idx):
      params, opt_state = carry
      batch_starts = starts[batch_idx]
      if mesh is not None:
        batch_starts = jax.lax.with_sharding_constraint(
            batch_starts, sharding_lib.batch_sharding(mesh))
      batch = _windows_batch(arrays, batch_starts, n, normalizer)
      if mesh is not None:
        batch = jax.lax.with_sharding_constraint(
            batch, sharding_lib.batch_sharding(mesh))
      (_, metrics), grads = jax.value_and_grad(loss_fn, has_aux=True)(
          params, batch, normalizer)
      updates, opt_state = opt.update(grads, opt_state, params)
      params = optax.apply_updates(params, updates)
      metrics = dict(metrics, grad_norm=optax.tree.norm(grads))
      return (params, opt_state), metrics

    (params, opt_state), metrics = jax.lax.scan(step, (params, opt_state),
                                                idx)
    finite = jnp.all(jnp.isfinite(metrics['loss']))
    metrics = jax.tree_util.tree_map(jnp.mean, metrics)
    metrics['finite'] = finite
    return params, opt_state, metrics

  if mesh is None:
    return run_epoch

  def run_epoch_sharded(*args):
    # Every input replicated on the mesh (a no-op from the second epoch on):
    # the data stays resident on each device, the batch is split in the step.
    return run_epoch(*sharding_lib.replicate(args, mesh))

  run_epoch_sharded.jitted = run_epoch  # to lower / inspect
  run_epoch_sharded.mesh = mesh
  return run_epoch_sharded


def make_eval_fn(config: SelfModelConfig, fit_config: FitConfig):
  """A jitted ``fn(params, normalizer, arrays, starts [C, c, 2]) -> metrics``
  averaging the losses over chunks of validation windows: unweighted (so
  fits of other ``column_weights`` compare), each also per column
  (``seq_per_dim`` [D], ...)."""
  return _eval_fn(config, fit_config.seq_len)


@functools.lru_cache(maxsize=16)
def _eval_fn(config, n):

  @jax.jit
  def run_eval(params, normalizer, arrays, starts):
    def one(chunk):
      batch = _windows_batch(arrays, chunk, n, normalizer)
      return selfmodel_loss(params, batch, config=config,
                            normalizer=normalizer, per_dim=True)[1]

    # Over the chunks only: a per-column metric keeps its columns.
    return jax.tree_util.tree_map(lambda x: jnp.mean(x, axis=0),
                                  jax.lax.map(one, starts))

  return run_eval


def _check_data(train, val, n: int) -> None:
  for name, ds in (('train', train), ('validation', val)):
    for k in ('obs', 'actions', 'next_obs'):
      x = np.asarray(getattr(ds, k))
      bad = ~np.isfinite(x)
      if bad.any():
        e, t = np.argwhere(bad)[0][:2]
        raise ValueError(
            f'{name} data has {int(bad.sum())} non-finite (NaN/inf) values '
            f'in {k} (first at env {e}, step {t}); drop those rows or '
            'collect the data again')
    if ds.steps_per_env < n:
      raise ValueError(
          f'{name} rows have {ds.steps_per_env} steps, fewer than seq_len '
          f'{n}; pass a smaller seq_len (--seq-len) or longer rows')
  if train.robot != val.robot:
    raise ValueError(f'train data is of {train.robot}, validation of '
                     f'{val.robot}')
  if train.sensor_names != val.sensor_names or (
      train.state_size, train.action_size) != (val.state_size,
                                               val.action_size):
    raise ValueError('train and validation data have different sensor '
                     'layouts or sizes')


def _val_starts(val, fit_config: FitConfig) -> np.ndarray:
  starts = all_starts(val, fit_config.seq_len)
  count = min(fit_config.val_windows, len(starts))
  c = min(fit_config.val_batch_size, count)
  count = count // c * c
  pick = np.linspace(0, len(starts) - 1, count).astype(int)
  return starts[pick].reshape(count // c, c, 2)


# What an ensemble member's bootstrap resamples: whole rows (since 7db2be0;
# before, window starts). Fit records hold it from 2026-12-18.
BOOTSTRAP_UNIT = 'rows'


def _kind(num_members: int | None, bootstrap: bool) -> str:
  if not num_members:
    return 'a single model'
  return f'an ensemble of {num_members}' + (' (bootstrap)' if bootstrap else '')


def _check_resume(record, config, fit_config, train, val, out_dir,
                  num_members: int | None = None,
                  bootstrap: bool = False) -> None:
  where = f'checkpoint in {out_dir}'
  # A single fit's record has no num_members; an ensemble's has K.
  theirs = (record.get('num_members'), bool(record.get('bootstrap', False)))
  if theirs != (num_members, bool(bootstrap)):
    raise ValueError(f'{where} is of {_kind(*theirs)}, this fit is of '
                     f'{_kind(num_members, bootstrap)}; use another out_dir')
  if record.get('robot') != train.robot:
    raise ValueError(f'{where} is of robot {record.get("robot")!r}, the data '
                     f'of {train.robot!r}; use another out_dir')
  if list(record.get('sensor_names', [])) != list(train.sensor_names):
    raise ValueError(f'{where} has another sensor layout than the data; use '
                     'another out_dir')
  for part, ds in (('train', train), ('val', val)):
    if record['fingerprints'][part] != ds.fingerprint():
      raise ValueError(
          f'{where} was fitted on other {part} data (fingerprint '
          f'{record["fingerprints"][part]}, this data {ds.fingerprint()}); '
          'use another out_dir to fit on new data')
  # Through from_dict: a checkpoint from before a config field existed
  # holds that field's default.
  if SelfModelConfig.from_dict(record['model_config']) != config:
    raise ValueError(f'{where} has model config {record["model_config"]}, '
                     f'not {config.to_dict()}; use another out_dir')
  # Through from_dict too: a field added since holds its default.
  old = {k: v for k, v in FitConfig.from_dict(
      record['fit_config']).to_dict().items() if k not in _RESUMABLE}
  new = {k: v for k, v in fit_config.to_dict().items() if k not in _RESUMABLE}
  if old != new:
    diff = {k: (old.get(k), new.get(k)) for k in new if old.get(k) != new[k]}
    raise ValueError(f'{where} was run with other fit settings {diff} '
                     f'(checkpoint, now); only {", ".join(_RESUMABLE)} may '
                     'change on resume')
  # Last, so that only a resume that goes ahead warns.
  if bootstrap and record.get('bootstrap_unit') != BOOTSTRAP_UNIT:
    # Fits before the key resampled window starts (or, from 7db2be0 on
    # 2026-12-17, rows): the record cannot say which, so warn, not refuse.
    warnings.warn(f'{where} does not record what its bootstrap resampled '
                  '(fits before 2026-12-17 drew window starts); this resume '
                  'draws whole rows for the remaining epochs', stacklevel=3)


def checkpoint_tree(state: dict[str, Any], params, opt_state,
                    best_params) -> dict[str, Any]:
  """What a fit checkpoints: the training state's layout (``initial_state``,
  also the restore template) with the loop's current parameters and optimizer
  state; the normaliser, linear baseline and key stay the state's."""
  return dict(state, params=params, opt_state=opt_state,
              best_params=best_params)


def end_epoch(mngr, epoch: int, tree: dict[str, Any], record: dict[str, Any],
              bar, postfix: dict[str, Any],
              progress_fn: Callable[[int, dict[str, Any]], None] | None,
              metrics: dict[str, Any]) -> None:
  """What every fit does after an epoch: checkpoint, progress bar, callback.

  Shared by :func:`fit` and ``ensemble.fit_ensemble``; ``epoch`` counts the
  epochs done (the callback gets the 0-based index of the one just run).
  """
  if mngr is not None:
    checkpoints.save_training(mngr, epoch, tree, record)
  if bar is not None:
    bar.update(1)
    bar.set_postfix(**postfix)
  if progress_fn is not None:
    progress_fn(epoch - 1, metrics)


def epoch_line(epoch: int, metrics: dict[str, Any]) -> str:
  """One line of text for a fit epoch's metrics (a ``progress_fn``'s).

  For scripts that print a line per epoch (``benchmarks/fit.py --verbose``,
  ``data_efficiency.py``'s stderr); an ensemble's per-member metrics show as
  their mean.

  Args:
    epoch: the 0-based index of the epoch just run.
    metrics: what :func:`fit` or ``fit_ensemble`` passes to ``progress_fn``.
  """
  v = {k: float(np.mean(metrics[k])) for k in (
      'train_loss', 'train_seq', 'val_seq', 'val_single')}
  return (f'epoch {epoch}: loss {v["train_loss"]:.4g} train_seq '
          f'{v["train_seq"]:.4g} val_seq {v["val_seq"]:.4g} val_single '
          f'{v["val_single"]:.4g} ({metrics["seconds"]:.2f} s, '
          f'{metrics["windows_per_s"]:.0f} windows/s)')


@dataclasses.dataclass(frozen=True)
class Members:
  """The bookkeeping that differs between one fit and K members fitted at
  once: early-stopping records (scalars for one fit, per-member lists for
  K), metrics, best-params selection and the stop messages.

  Attributes:
    k: None for one model (:func:`fit`), else the ensemble's K.
  """

  k: int | None = None

  def initial(self) -> dict[str, Any]:
    return self._pack({'best_val': [math.inf] * (self.k or 1),
                       'best_epoch': [-1] * (self.k or 1),
                       'bad_epochs': [0] * (self.k or 1)})

  def _lists(self, early: dict[str, Any]) -> dict[str, list]:
    return {k: [v] for k, v in early.items()} if self.k is None else early

  def _pack(self, lists: dict[str, list]) -> dict[str, Any]:
    return {k: v[0] for k, v in lists.items()} if self.k is None else lists

  def waiting(self, early: dict[str, Any]) -> int:
    """Epochs since the last improvement, of the member that improved last."""
    return min(self._lists(early)['bad_epochs'])

  def update(self, early: dict[str, Any], scores: np.ndarray, epoch: int,
             min_delta: float) -> tuple[dict[str, Any], np.ndarray]:
    """(the new record, improved [K] bool) after an epoch's scores [K]."""
    e = self._lists(early)
    improved = np.array([s < b * (1 - min_delta) or be < 0 for s, b, be in
                         zip(scores, e['best_val'], e['best_epoch'])])
    return self._pack({
        'best_val': [float(s) if i else b for s, b, i in zip(
            scores, e['best_val'], improved)],
        'best_epoch': [epoch if i else b for b, i in zip(
            e['best_epoch'], improved)],
        'bad_epochs': [0 if i else c + 1 for c, i in zip(
            e['bad_epochs'], improved)]}), improved

  def pick_best(self, improved: np.ndarray, params, best_params):
    if self.k is None:
      return params if improved[0] else best_params
    mask = jnp.asarray(improved)

    def pick(n, o):  # per member (leading axis)
      return jnp.where(mask.reshape((-1,) + (1,) * (n.ndim - 1)), n, o)
    return jax.tree_util.tree_map(pick, params, best_params)

  def value(self, x):
    """A metric for the history: a float, or a per-member list."""
    return float(x) if self.k is None else np.asarray(x).tolist()

  def diverged(self, epoch: int, bad: np.ndarray, loss, scores,
               monitor: str) -> str:
    keep = (f'kept the params of epoch {epoch - 1} and the last good '
            'checkpoint; try a lower learning_rate or grad_clip')
    if self.k is None:
      return (f'diverged in epoch {epoch} (train loss {float(loss)}, '
              f'validation {monitor} {float(scores[0])}); {keep}')
    return (f'diverged in epoch {epoch} (members {np.flatnonzero(bad).tolist()}'
            f': train loss {np.asarray(loss)[bad].tolist()}, validation '
            f'{monitor} {scores[bad].tolist()}); {keep}')

  def plateau(self, early: dict[str, Any], patience: int) -> str:
    if self.k is None:
      return (f'plateau: no validation improvement in {patience} epochs '
              f'(best epoch {early["best_epoch"]})')
    return (f'plateau: no validation improvement in {patience} epochs for '
            f'any member (best epochs {early["best_epoch"]})')

  def first_epoch(self, early: dict[str, Any], epochs_run: int) -> str | None:
    """A warning when an ensemble member kept its first epoch's weights.

    Its monitor never improved on epoch 0 while the fit ran on, so it is
    far less trained than the others (its total loss usually kept
    falling). Session 69 (benchmarks/RESULTS.md): on halfcheetah every
    penalised ensemble with such a member taught PPO to stand still, and
    the same fits without it walked.
    """
    if self.k is None or epochs_run < 2:
      return None
    stuck = [i for i, b in enumerate(early['best_epoch']) if b == 0]
    if not stuck:
      return None
    return (f'ensemble members {stuck} kept their first epoch (best epochs '
            f'{early["best_epoch"]} over {epochs_run}): their validation '
            'monitor never improved after epoch 0, so they are barely '
            'trained and inflate the disagreement; keep the last epoch '
            "(FitConfig(keep='last'), zsl fit --keep last: resuming this "
            'fit with it trains nothing), refit with another seed, drop '
            'them or pick the epoch on another monitor')

  def postfix(self, metrics: dict[str, Any], early: dict[str, Any]
              ) -> dict[str, Any]:
    out = {'loss': f'{np.mean(metrics["train_loss"]):.4f}',
           'val_seq': f'{np.mean(metrics["val_seq"]):.4f}'}
    if self.k is None:
      out['best'] = early['best_epoch']
    return out


def run_fit_loop(members: Members, train, val, fit_config: FitConfig,
                 state: dict[str, Any], starts: np.ndarray,
                 val_starts: np.ndarray, *, out_dir: str | None,
                 record_base: dict[str, Any], run_epoch, run_eval,
                 epoch_keys: Callable[[jax.Array], jax.Array], mesh=None,
                 check_resume: Callable[[dict[str, Any]], None],
                 desc: str, progress: bool,
                 progress_fn: Callable[[int, dict[str, Any]], None] | None
                 ) -> tuple[Any, dict[str, Any]]:
  """The epoch loop of :func:`fit` and ``ensemble.fit_ensemble``.

  Resumes from ``out_dir``'s latest checkpoint (after ``check_resume`` on
  its record), then per epoch: ``run_epoch`` (params, opt_state, normaliser,
  data, starts, ``epoch_keys(fold_in(key, epoch))``), ``run_eval`` on the
  validation windows, divergence check, early stopping, checkpoint, bar and
  callback.

  Returns:
    (the params ``fit_config.keep`` names: each member's best on the
    monitor, or the last epoch's; history: per-epoch lists and
    ``best_epoch``, ``best_val``, ``monitor``, ``keep``, ``stop_reason``,
    ``resumed_from``, ``step``, ``epochs_run``).
  """
  # Names checked now, not after the first epoch's minutes.
  fit_config.monitor_index(train.sensor_names)
  fit_config.weights_for(train.sensor_names)
  normalizer = state['normalizer']
  history: dict[str, Any] = {k: [] for k in (
      ['epoch'] + [f'train_{m}' for m in _METRICS] + ['grad_norm'] +
      [f'val_{m}' for m in _METRICS] + ['seconds', 'windows_per_s'])}
  early = members.initial()
  start_epoch, step, stop_reason, resumed_from = 0, 0, None, None
  mngr = checkpoints.manager(out_dir) if out_dir else None
  try:
    if mngr is not None:
      last, record = checkpoints.read_record(mngr)
      if last is not None:
        check_resume(record)
        state = checkpoints.restore_training(mngr, last, state)
        history, early = record['history'], record['early_stop']
        start_epoch, step = record['epoch'], record['step']
        stop_reason = record.get('stop_reason')
        if stop_reason and stop_reason.startswith('plateau') and (
            members.waiting(early) < fit_config.patience):
          stop_reason = None  # more patience now: go on
        resumed_from = last

    arrays = tuple(jax.device_put(np.asarray(x)) for x in (
        train.obs, train.actions, train.next_obs, train.dones))
    val_arrays = tuple(jax.device_put(np.asarray(x)) for x in (
        val.obs, val.actions, val.next_obs, val.dones))
    starts_d, val_starts_d = jax.device_put(starts), jax.device_put(
        val_starts)
    if mesh is not None:  # data parallel: the data resident on every
      # device once, not copied there every epoch
      arrays, starts_d = sharding_lib.replicate((arrays, starts_d), mesh)
    epoch_key = jax.random.fold_in(state['rng'], 0xE90C)

    bar = None
    if progress:
      from tqdm.auto import tqdm
      bar = tqdm(total=fit_config.max_epochs, initial=start_epoch, desc=desc,
                 unit='epoch')
    params, opt_state = state['params'], state['opt_state']
    best_params = state['best_params']
    windows = fit_config.num_batches * fit_config.batch_size * (members.k or 1)
    epoch = start_epoch
    while stop_reason is None and epoch < fit_config.max_epochs:
      t0 = time.perf_counter()
      new_params, new_opt, tm = run_epoch(
          params, opt_state, normalizer, arrays, starts_d,
          epoch_keys(jax.random.fold_in(epoch_key, epoch)))
      vm = run_eval(new_params, normalizer, val_arrays, val_starts_d)
      tm, vm = jax.device_get((tm, vm))
      seconds = time.perf_counter() - t0
      scores = monitor_scores(vm, fit_config, train.sensor_names)
      bad = ~(np.atleast_1d(np.asarray(tm['finite'], bool)) &
              np.isfinite(scores))
      if bad.any():
        stop_reason = members.diverged(epoch, bad, tm['loss'], scores,
                                       fit_config.monitor)
        break
      params, opt_state = new_params, new_opt
      step += fit_config.num_batches
      early, improved = members.update(early, scores, epoch,
                                       fit_config.min_delta)
      best_params = members.pick_best(improved, params, best_params)
      metrics = {f'train_{m}': members.value(tm[m]) for m in _METRICS}
      metrics.update({f'val_{m}': members.value(vm[m]) for m in _METRICS})
      metrics.update(grad_norm=members.value(tm['grad_norm']),
                     seconds=seconds, windows_per_s=windows / seconds)
      history['epoch'].append(epoch)
      for k, v in metrics.items():
        history[k].append(v)
      epoch += 1
      if members.waiting(early) >= fit_config.patience:
        stop_reason = members.plateau(early, fit_config.patience)
      end_epoch(
          mngr, epoch,
          checkpoint_tree(state, params, opt_state, best_params),
          dict(record_base, epoch=epoch, step=step, early_stop=early,
               history=history, stop_reason=stop_reason),
          bar, members.postfix(metrics, early), progress_fn, metrics)
    if bar is not None:
      bar.close()
    if stop_reason is None:
      stop_reason = f'max_epochs ({fit_config.max_epochs}) reached'
  finally:
    if mngr is not None:
      mngr.close()

  if stop_reason.startswith('diverged'):
    kind = 'self-model fit' if members.k is None else \
        'self-model ensemble fit'
    warnings.warn(f'{kind} {stop_reason}', RuntimeWarning)
  if fit_config.keep == 'best':
    kept, stuck = best_params, members.first_epoch(early, epoch)
  else:  # no member is held at its first epoch, whatever the monitor said
    kept, stuck = params, None
  if stuck:
    warnings.warn(stuck, RuntimeWarning)
  return kept, dict(
      history, best_epoch=early['best_epoch'], best_val=early['best_val'],
      monitor=fit_config.monitor, keep=fit_config.keep,
      stop_reason=stop_reason, resumed_from=resumed_from, step=step,
      epochs_run=epoch)


def fit_outcome(history: dict[str, Any]) -> dict[str, Any]:
  """How a fit ended, as plain JSON values (for reports and summaries).

  Args:
    history: what :func:`fit` or ``fit_ensemble`` returned beside the model.

  Returns:
    ``best_epoch``, ``best_val`` (per member lists for an ensemble),
    ``monitor``, ``keep`` (whose weights the model holds: ``best_epoch``'s
    or the last), ``stop_reason``, ``epochs_run`` and ``resumed_from`` (the
    epoch a resumed fit went on after, else None: a resumed fit's wall time
    counts only the epochs of its own process).
  """
  from zsl_jax.jsonio import plain
  return {k: plain(history.get(k, 'best' if k == 'keep' else None))
          for k in ('best_epoch', 'best_val', 'monitor', 'keep',
                    'stop_reason', 'epochs_run', 'resumed_from')}


def fit(train, val, model_config: SelfModelConfig | None = None,
        fit_config: FitConfig | None = None, out_dir: str | None = None,
        progress_fn: Callable[[int, dict[str, Any]], None] | None = None,
        progress: bool = False) -> tuple[SelfModel, dict[str, Any]]:
  """Fits a self-model.

  Args:
    train: training :class:`zsl_jax.data.Dataset`.
    val: held-out dataset (other rows of the same robot).
    model_config: sizes; its data fields are filled from ``train``.
    fit_config: how to fit; default ``FitConfig()``.
    out_dir: checkpoint folder; a fit there is resumed.
    progress_fn: called as ``progress_fn(epoch, metrics)`` after each epoch.
    progress: show a tqdm bar.

  Returns:
    (model with the best validation params, or the last epoch's where
    ``fit_config.keep`` is 'last', history dict: per-epoch lists
    ``epoch``, ``train_*``, ``val_*``, ``seconds``, ``windows_per_s``, and
    ``best_epoch``, ``best_val``, ``stop_reason``, ``resumed_from``).

  Raises:
    ValueError: bad data (NaN, rows shorter than seq_len, mismatched parts)
      or a checkpoint in ``out_dir`` of other data or settings.
  """
  fit_config = fit_config or FitConfig()
  config = (model_config or SelfModelConfig()).for_data(
      train.robot, train.sensor_names, train.state_size, train.action_size)
  n = fit_config.seq_len
  _check_data(train, val, n)
  starts = all_starts(train, n)
  val_starts = _val_starts(val, fit_config)
  if val_starts.size == 0:
    raise ValueError('no validation windows')

  normalizer = Normalizer.fit(train.obs, train.next_obs,
                              std_floor=fit_config.std_floor)
  linear = fit_linear(train, normalizer)
  state = initial_state(config, fit_config, normalizer, linear)
  record_base = {
      'robot': train.robot, 'sensor_names': list(train.sensor_names),
      'fingerprints': {'train': train.fingerprint(),
                       'val': val.fingerprint()},
      'model_config': config.to_dict(), 'fit_config': fit_config.to_dict(),
  }

  run_epoch = make_epoch_fn(config, fit_config)
  best_params, loop = run_fit_loop(
      Members(None), train, val, fit_config, state, starts, val_starts,
      out_dir=out_dir, record_base=record_base, run_epoch=run_epoch,
      run_eval=make_eval_fn(config, fit_config),
      epoch_keys=lambda key: key, mesh=getattr(run_epoch, 'mesh', None),
      check_resume=lambda record: _check_resume(
          record, config, fit_config, train, val, out_dir),
      desc=f'fit {train.robot}', progress=progress, progress_fn=progress_fn)

  model = SelfModel(params=best_params, normalizer=normalizer, linear=linear,
                    config=config)
  if out_dir:
    checkpoints.save_model(out_dir, model)
  return model, loop
