"""An ensemble of self-models: K members fitted together, one normaliser.

PPO inside a learned model finds the states where the model is wrong in its
favour. K members fitted from their own initialisation and minibatch order
agree where the data pinned the dynamics down and drift apart where it did
not; their spread is the model's own measure of what it does not know (the
model env turns it into a penalty or an episode end)::

  model, history = fit_ensemble(train, val, SelfModelConfig(), FitConfig(),
                                num_members=5, out_dir='runs/ant/ensemble')
  model = load('runs/ant/ensemble')                # SelfModel or EnsembleModel
  mean = model.imagine(states0, actions)           # [B, T, D]
  members = model.imagine_members(states0, actions)   # [K, B, T, D]
  mean, spread = model.imagine_with_spread(states0, actions)

``EnsembleModel`` has :class:`SelfModel`'s API (observe / predict /
reconstruct / imagine / rollout / evaluate / save / load); its params are
the members' params stacked on a leading axis K and every method ``vmap``s
the single model's pure functions over it. The hidden state gains that
leading axis: ``{'gru': [K, ..., H], 'state': [K, ..., D]}``. Single-state
outputs (``predict``, ``imagine``, ``reconstruct``) are the members' mean.

The fit ``vmap``s the single model's jitted epoch over the members: one
compiled program steps all K at once. Member 0 gets the very keys of
``fit`` with the same seed (init and minibatch order), so without bootstrap
it *is* that single fit (to float rounding: the vmapped program may round
differently), and a K = 1 ensemble reproduces ``fit``; member k > 0 folds k
into each key.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from zsl_jax.selfmodel import checkpoints
from zsl_jax.selfmodel import training as training_lib
from zsl_jax.selfmodel.evaluation import fit_linear
from zsl_jax.selfmodel.model import (Hidden, SelfModel, SelfModelConfig,
                                     imagine_n, init_params, observe_n,
                                     predict_n, reconstruct_n)
from zsl_jax.selfmodel.normalizer import Normalizer
from zsl_jax.selfmodel.training import FitConfig

# The fit's own helpers (data checks, validation windows, resume checks,
# the epoch loop), so an ensemble fit refuses and resumes exactly as fit()
# does.
# pylint: disable=protected-access


# -- helpers ----------------------------------------------------------------
def member_keys(key: jax.Array, num_members: int) -> jax.Array:
  """[K, ...] keys: member 0 gets ``key`` itself (so it repeats a single
  model's draws), member k > 0 ``fold_in(key, k)``."""
  return jnp.stack([key] + [jax.random.fold_in(key, k)
                            for k in range(1, num_members)])


def stack_trees(trees: Sequence[Any]) -> Any:
  """Pytrees of one structure -> one pytree, leaves stacked on axis 0."""
  return jax.tree_util.tree_map(lambda *xs: jnp.stack(xs), *trees)


def disagreement(members_n: jax.Array) -> jax.Array:
  """How much the members disagree about a prediction.

  Args:
    members_n: [K, ..., D] the members' predictions in *normalised* units
      (each dimension relative to its spread in the training data, so that
      a joint angle and a velocity weigh alike).

  Returns:
    [...]: the mean over the D dimensions of the standard deviation across
    the K members (population std; 0 for K = 1).
  """
  return jnp.mean(jnp.std(members_n, axis=0), axis=-1)


# -- the model --------------------------------------------------------------
@struct.dataclass
class EnsembleModel:
  """K self-models of one robot with one normaliser.

  Attributes:
    params: flax params of ``SelfModelNet``, every leaf [K, ...].
    normalizer: state statistics of the training data (shared: the members
      see the same units, so their predictions can be compared).
    linear: [D + A + 1, D] least-squares baseline (``evaluate``), or None.
    config: sizes (static), the same for every member.
  """

  params: Any
  normalizer: Normalizer
  linear: jax.Array | None = None
  config: SelfModelConfig = struct.field(pytree_node=False,
                                         default=SelfModelConfig())

  # -- construction -----------------------------------------------------------
  @classmethod
  def create(cls, config: SelfModelConfig, rng: jax.Array,
             normalizer: Normalizer | None = None,
             num_members: int = 5) -> 'EnsembleModel':
    """K randomly initialised members (keys from :func:`member_keys`)."""
    if num_members < 1:
      raise ValueError(f'num_members must be positive, got {num_members}')
    if config.state_size < 1 or config.action_size < 1:
      raise ValueError('config.state_size and config.action_size must be set '
                       '(use SelfModelConfig.for_data)')
    keys = member_keys(rng, num_members)
    params = stack_trees([init_params(config, k) for k in keys])
    if normalizer is None:
      normalizer = Normalizer.identity(config.state_size)
    return cls(params=params, normalizer=normalizer, config=config)

  @classmethod
  def from_members(cls, members: Sequence[SelfModel]) -> 'EnsembleModel':
    """Stacks single models of one config and one normaliser."""
    members = list(members)
    if not members:
      raise ValueError('no members')
    first = members[0]
    for i, m in enumerate(members[1:], 1):
      if m.config != first.config:
        raise ValueError(f'member {i} has another config than member 0')
      same = jax.tree_util.tree_map(lambda a, b: bool(np.array_equal(a, b)),
                                    m.normalizer, first.normalizer)
      if not all(jax.tree_util.tree_leaves(same)):
        raise ValueError(f'member {i} has another normaliser than member 0: '
                         'the members must share one set of units')
    return cls(params=stack_trees([m.params for m in members]),
               normalizer=first.normalizer, linear=first.linear,
               config=first.config)

  def member(self, k: int) -> SelfModel:
    """Member k as a single :class:`SelfModel`."""
    if not 0 <= k < self.num_members:
      raise IndexError(f'member {k} of {self.num_members}')
    return SelfModel(params=jax.tree_util.tree_map(lambda x: x[k],
                                                   self.params),
                     normalizer=self.normalizer, linear=self.linear,
                     config=self.config)

  @property
  def num_members(self) -> int:
    """K (static: read from the params' leading axis)."""
    return int(jax.tree_util.tree_leaves(self.params)[0].shape[0])

  @classmethod
  def load(cls, path: str) -> 'EnsembleModel':
    """Loads an ensemble written by :meth:`save` or ``fit_ensemble``."""
    model = checkpoints.load_model(path)
    if not isinstance(model, cls):
      raise ValueError(f'{path} holds a single self-model, not an ensemble; '
                       'load it with SelfModel.load or zsl_jax.selfmodel.load')
    return model

  def save(self, path: str) -> str:
    """Writes the ensemble (one orbax checkpoint) under ``path``."""
    return checkpoints.save_model(path, self)

  # -- one step ---------------------------------------------------------------
  def init_hidden(self, batch_shape: tuple[int, ...] = ()) -> Hidden:
    """``{'gru': [K, *batch_shape, H], 'state': [K, *batch_shape, D]}``."""
    shape = (self.num_members,) + tuple(batch_shape)
    return {'gru': jnp.zeros(shape + (self.config.hidden_size,), jnp.float32),
            'state': jnp.zeros(shape + (self.config.state_size,),
                               jnp.float32)}

  def observe(self, h: Hidden, state: jax.Array) -> Hidden:
    """Every member folds in the same real observation [..., D] (raw)."""
    s = self.normalizer.normalize(state.astype(jnp.float32))
    return jax.vmap(lambda p, h: observe_n(self.config, p, h, s))(
        self.params, h)

  def predict_members(self, h: Hidden, action: jax.Array
                      ) -> tuple[Hidden, jax.Array]:
    """One imagined step of every member.

    Args:
      h: hidden state [K, ...].
      action: [..., A] in [-1, 1] (the same action for every member).

    Returns:
      (next hidden state, [K, ..., D] predictions in raw units).
    """
    action = action.astype(jnp.float32)
    h, s = jax.vmap(lambda p, h: predict_n(self.config, p, self.normalizer,
                                           h, action))(self.params, h)
    return h, self.normalizer.denormalize(s)

  def predict(self, h: Hidden, action: jax.Array
              ) -> tuple[Hidden, jax.Array]:
    """One imagined step; the prediction is the members' mean [..., D]."""
    h, s = self.predict_members(h, action)
    return h, jnp.mean(s, axis=0)

  def reconstruct(self, h: Hidden) -> jax.Array:
    """The members' mean decoded state [..., D], raw units."""
    s = jax.vmap(lambda p, h: reconstruct_n(self.config, p, self.normalizer,
                                            h))(self.params, h)
    return self.normalizer.denormalize(jnp.mean(s, axis=0))

  # -- open loop --------------------------------------------------------------
  def imagine_members_normalized(self, s0: jax.Array, actions: jax.Array
                                 ) -> jax.Array:
    """Open loop in normalised units: s0 [..., D], actions [..., T, A] ->
    [K, ..., T, D]."""
    return jax.vmap(lambda p: imagine_n(self.config, p, self.normalizer, s0,
                                        actions))(self.params)

  def imagine_normalized(self, s0: jax.Array, actions: jax.Array
                         ) -> jax.Array:
    """The members' mean open loop, normalised [..., T, D]."""
    return jnp.mean(self.imagine_members_normalized(s0, actions), axis=0)

  def imagine_members(self, states0: jax.Array, actions: jax.Array
                      ) -> jax.Array:
    """Every member's open-loop prediction.

    Args:
      states0: [B, D] S_0, raw units (any leading dims).
      actions: [B, T, A] actions A_1..A_T.

    Returns:
      [K, B, T, D] predicted S_1..S_T per member, raw units.
    """
    return self.normalizer.denormalize(self.imagine_members_normalized(
        self.normalizer.normalize(states0.astype(jnp.float32)),
        actions.astype(jnp.float32)))

  def imagine(self, states0: jax.Array, actions: jax.Array) -> jax.Array:
    """The members' mean open-loop prediction [B, T, D], raw units."""
    return jnp.mean(self.imagine_members(states0, actions), axis=0)

  def imagine_with_spread(self, states0: jax.Array, actions: jax.Array
                          ) -> tuple[jax.Array, jax.Array]:
    """(mean [B, T, D], spread [B, T, D]): the members' mean and standard
    deviation per dimension, raw units."""
    members = self.imagine_members(states0, actions)
    return jnp.mean(members, axis=0), jnp.std(members, axis=0)

  def disagreement(self, states0: jax.Array, actions: jax.Array
                   ) -> jax.Array:
    """[B, T] :func:`disagreement` along the open loop (normalised units)."""
    return disagreement(self.imagine_members_normalized(
        self.normalizer.normalize(states0.astype(jnp.float32)),
        actions.astype(jnp.float32)))

  def rollout(self, policy_fn: Callable[[jax.Array, jax.Array], jax.Array],
              states0: jax.Array, horizon: int, rng: jax.Array,
              return_members: bool = False):
    """Runs a policy inside the ensemble, open loop; it sees the mean.

    Args:
      policy_fn: ``(obs [B, D], rng) -> action [B, A]``; obs in raw units.
      states0: [B, D] first states, raw units.
      horizon: T steps (static).
      rng: key; split once per step for the policy.
      return_members: also return every member's states.

    Returns:
      (states [B, T, D] the members' mean, actions [B, T, A]) and, with
      ``return_members``, the members' states [K, B, T, D] as a third item.
    """
    h = self.observe(self.init_hidden(states0.shape[:-1]), states0)

    def step(carry, key):
      h, obs = carry
      action = policy_fn(obs, key)
      h, members = self.predict_members(h, action)
      obs = jnp.mean(members, axis=0)
      return (h, obs), (obs, action, members)

    _, (states, actions, members) = jax.lax.scan(
        step, (h, states0.astype(jnp.float32)),
        jax.random.split(rng, horizon))
    states, actions = jnp.moveaxis(states, 0, -2), jnp.moveaxis(actions, 0,
                                                                -2)
    if return_members:
      # scan stacks time first: [T, K, B, D] -> [K, B, T, D].
      return states, actions, jnp.moveaxis(members, 0, -2)
    return states, actions

  def evaluate(self, dataset, **kwargs) -> dict[str, Any]:
    """Open-loop error of the mean and of one member vs horizon; see
    :func:`zsl_jax.selfmodel.evaluation.evaluate`."""
    from zsl_jax.selfmodel import evaluation
    return evaluation.evaluate(self, dataset, **kwargs)


def load(path: str) -> SelfModel | EnsembleModel:
  """Whatever a checkpoint folder holds: a SelfModel or an EnsembleModel."""
  return checkpoints.load_model(path)


# -- disagreement on real data ------------------------------------------------
@jax.jit
def _disagreement_along(model, s0, actions):
  """[B, n] disagreement along open loops from raw s0 [B, D]."""
  return disagreement(model.imagine_members_normalized(
      model.normalizer.normalize(s0), actions))


def disagreement_stats(model: EnsembleModel, dataset, *,
                       horizon: int = 100, max_windows: int = 1024,
                       quantiles: Sequence[float] = (0.5, 0.9, 0.99, 1.0)
                       ) -> dict[str, Any]:
  """How much the members disagree along open loops of real data.

  The scale against which to set the model env's
  ``disagreement_threshold`` (MOReL sets its threshold from the data's own
  disagreement the same way): windows of the dataset's recorded actions
  from its real states, inside one episode, open loop for ``horizon``
  steps (less if the data holds no window that long).

  Args:
    model: an ensemble.
    dataset: real data, usually the validation part.
    horizon: open-loop steps (the fit's seq_len is the natural choice: the
      horizon the members were trained to predict).
    max_windows: at most this many windows, evenly spread.
    quantiles: which quantiles of the per-step values to report.

  Returns:
    JSON-able dict: ``horizon``, ``num_windows``, ``mean``, ``quantiles``
    {q: value} over every (window, step), ``curve`` (mean per step).

  Raises:
    ValueError: the data holds no window of 1 step.
  """
  n = min(int(horizon), dataset.steps_per_env)
  starts = dataset.window_starts(n)
  while len(starts) == 0 and n > 1:
    n = max(1, n // 2)
    starts = dataset.window_starts(n)
  if len(starts) == 0:
    raise ValueError('the dataset holds no window')
  if len(starts) > max_windows:
    starts = starts[np.linspace(0, len(starts) - 1,
                                max_windows).astype(int)]
  s0, acts, _ = dataset.windows(starts, n)
  d = np.asarray(_disagreement_along(model, jnp.asarray(s0),
                                     jnp.asarray(acts)), np.float64)
  return {'horizon': int(n), 'num_windows': int(len(starts)),
          'mean': float(d.mean()),
          'quantiles': {str(q): float(np.quantile(d, q))
                        for q in quantiles},
          'curve': [float(v) for v in d.mean(axis=0)]}


# -- fitting ------------------------------------------------------------------
def ensemble_initial_state(config: SelfModelConfig, fit_config: FitConfig,
                           num_members: int,
                           normalizer: Normalizer | None = None,
                           linear: jax.Array | None = None
                           ) -> dict[str, Any]:
  """The training state of K members at epoch 0 (also the restore
  template): :func:`training.initial_state` with every member's params and
  optimiser state stacked on a leading axis."""
  single = training_lib.initial_state(config, fit_config, normalizer, linear)
  keys = member_keys(jax.random.fold_in(single['rng'], 0x5E1F), num_members)
  params = stack_trees([init_params(config, k) for k in keys])
  opt = training_lib.make_optimizer(fit_config)
  return dict(single, params=params, best_params=params,
              opt_state=jax.vmap(opt.init)(params))


def _ensemble_epoch_fn(config, fit_config, bootstrap: bool):
  # One device: the members are the batch axis here. (A K-member fit over
  # several devices would rather split members than minibatches.)
  return _vmapped_epoch(training_lib.make_epoch_fn(config, fit_config,
                                                   data_parallel=False),
                        bool(bootstrap))


@functools.lru_cache(maxsize=16)
def _vmapped_epoch(one, bootstrap: bool):
  # Keyed by the single model's (cached) epoch function, so fits that differ
  # only in what the epoch does not read (the seed, patience) share it.
  # params, opt_state, keys per member; normaliser and data shared; starts
  # per member only when each has its own bootstrap sample.
  return jax.jit(jax.vmap(one, in_axes=(0, 0, None, None,
                                        0 if bootstrap else None, 0)))


def _ensemble_eval_fn(config, fit_config):
  return _vmapped_eval(training_lib.make_eval_fn(config, fit_config))


@functools.lru_cache(maxsize=16)
def _vmapped_eval(one):
  return jax.jit(jax.vmap(one, in_axes=(0, None, None, None)))


def bootstrap_starts(starts: np.ndarray, num_members: int, seed: int
                     ) -> np.ndarray:
  """[K, M, 2]: per member a bootstrap of the data's rows, as window starts.

  Each member draws as many rows (whole trajectories, ``starts[:, 0]``) as
  the data has, with replacement, and keeps every window start of each
  drawn row, once per draw. Rows, not single windows: windows of one row
  overlap in all but a step, so a resample of window starts leaves every
  tuple in the data about as often as before, and members that differ only
  in that see the same dynamics. A row left out is data the member never
  saw, which is what makes members disagree where the data is thin.

  Args:
    starts: [M, 2] (row, t) window starts (``training.all_starts``).
    num_members: K.
    seed: the fit's seed; member k's draw is fixed by (seed, k).

  Returns:
    [K, M, 2]: M starts per member, so that members stack for ``vmap``
    (exact where rows have the same number of starts, as ``all_starts``
    gives; otherwise M are drawn from the member's rows).
  """
  starts = np.asarray(starts)
  rows, inverse = np.unique(starts[:, 0], return_inverse=True)
  by_row = [np.flatnonzero(inverse == r) for r in range(len(rows))]
  out = []
  for k in range(num_members):
    rng = np.random.default_rng([seed, k, 0xB007])
    drawn = rng.integers(0, len(rows), len(rows))
    idx = np.concatenate([by_row[r] for r in drawn])
    if len(idx) != len(starts):  # rows of unequal length
      idx = rng.choice(idx, len(starts), replace=True)
    out.append(starts[idx])
  return np.stack(out)


def fit_ensemble(train, val, model_config: SelfModelConfig | None = None,
                 fit_config: FitConfig | None = None, *,
                 num_members: int = 5, bootstrap: bool = False,
                 out_dir: str | None = None,
                 progress_fn: Callable[[int, dict[str, Any]], None] | None
                 = None, progress: bool = False
                 ) -> tuple[EnsembleModel, dict[str, Any]]:
  """Fits K self-models together in one jitted, vmapped epoch.

  Every member has its own init key and minibatch order (and, with
  ``bootstrap``, its own resample of the training rows); all share the
  normaliser, the data on device and the validation windows. Each member
  keeps its own best-validation params; the fit stops once every member has
  gone ``patience`` epochs without improving (so K = 1 stops where ``fit``
  does). Checkpoints, resume and divergence work as in ``fit``: one orbax
  checkpoint holds all members; if any member's loss turns non-finite the
  fit stops there, keeps every member's params of the epoch before and
  warns.

  Args:
    train: training :class:`zsl_jax.data.Dataset`.
    val: held-out dataset.
    model_config: sizes; its data fields are filled from ``train``.
    fit_config: how to fit; default ``FitConfig()``.
    num_members: K.
    bootstrap: each member draws its windows from its own resample (with
      replacement) of the training rows (whole trajectories:
      :func:`bootstrap_starts`), instead of from all of them.
    out_dir: checkpoint folder; a fit there is resumed.
    progress_fn: called as ``progress_fn(epoch, metrics)`` after each epoch
      (per-member lists).
    progress: show a tqdm bar.

  Returns:
    (the ensemble of every member's best params, history: per-epoch lists
    of per-member lists ``train_*``, ``val_*``, ``grad_norm``; per-epoch
    ``seconds``, ``windows_per_s`` (all members' windows); per-member
    ``best_epoch``, ``best_val``; ``stop_reason``, ``resumed_from``, ...).

  Raises:
    ValueError: bad data, bad K, or a checkpoint in ``out_dir`` of other
      data, settings or K.
  """
  if int(num_members) < 1:
    raise ValueError(f'num_members must be positive, got {num_members}')
  k_members = int(num_members)
  fit_config = fit_config or FitConfig()
  config = (model_config or SelfModelConfig()).for_data(
      train.robot, train.sensor_names, train.state_size, train.action_size)
  n = fit_config.seq_len
  training_lib._check_data(train, val, n)
  starts = training_lib.all_starts(train, n)
  val_starts = training_lib._val_starts(val, fit_config)
  if val_starts.size == 0:
    raise ValueError('no validation windows')
  if bootstrap:
    starts = bootstrap_starts(starts, k_members, fit_config.seed)

  normalizer = Normalizer.fit(train.obs, train.next_obs,
                              std_floor=fit_config.std_floor)
  linear = fit_linear(train, normalizer)
  state = ensemble_initial_state(config, fit_config, k_members, normalizer,
                                 linear)
  record_base = {
      'robot': train.robot, 'sensor_names': list(train.sensor_names),
      'fingerprints': {'train': train.fingerprint(),
                       'val': val.fingerprint()},
      'model_config': config.to_dict(), 'fit_config': fit_config.to_dict(),
      'num_members': k_members, 'bootstrap': bool(bootstrap),
  }
  if bootstrap:  # what a resample draws (training._check_resume reads it)
    record_base['bootstrap_unit'] = training_lib.BOOTSTRAP_UNIT

  best_params, loop = training_lib.run_fit_loop(
      training_lib.Members(k_members), train, val, fit_config, state, starts,
      val_starts, out_dir=out_dir, record_base=record_base,
      run_epoch=_ensemble_epoch_fn(config, fit_config, bool(bootstrap)),
      run_eval=_ensemble_eval_fn(config, fit_config),
      epoch_keys=lambda key: member_keys(key, k_members),
      check_resume=lambda record: training_lib._check_resume(
          record, config, fit_config, train, val, out_dir,
          num_members=k_members, bootstrap=bootstrap),
      desc=f'fit {train.robot} x{k_members}', progress=progress,
      progress_fn=progress_fn)

  model = EnsembleModel(params=best_params, normalizer=normalizer,
                        linear=linear, config=config)
  if out_dir:
    checkpoints.save_model(out_dir, model)
  return model, dict(loop, num_members=k_members, bootstrap=bool(bootstrap))
