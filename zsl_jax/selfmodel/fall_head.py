"""A fall head: the probability that the model's robot falls on a step.

A self-model trained with a squared error predicts the *mean* next state.
Where a fall's timing is chaotic (ant: random actions push the base up to
about a metre and it drops through the floor, median 73 steps from a
reset), the mean of many futures never falls. Session 58 found that ant's
heading-frame models forecast no fall within 200 steps in any of 64
random-action episodes, 62 of which fell in MJX, so a policy's forecast
ran 200 steps where MJX's ended after 60 to 123. The open loop's hidden
state still holds some of what comes (on held-out rows this head tells
the fall step apart at an AUC of 0.69 to 0.73), so this head learns that
probability, as Dreamer's continue predictor does, and
``ModelEnv(fall_head=...)`` ends episodes with it.

The head is a logistic regression on the self-model's open-loop hidden state
(the GRU state and the state estimate of every member, standardised), fit
after the self-model, which stays frozen: its features are what the model
env will compute, open loops from a corrector step on a real state. Labels
are the data's ``terminated`` flags (a fall, not the time limit), each
window counted up to its first episode end.

Example::

  head, record = fit_fall_head(model, train, val)
  head.save('runs/ant/ensemble/fall_head.npz')
  env = ModelEnv(model, 'ant', fall_head=FallHead.load(...))
"""

from __future__ import annotations

import dataclasses
import json
import os
import time
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import optax
from flax import struct

from zsl_jax import data as data_lib
from zsl_jax.selfmodel.training import all_starts


@struct.dataclass
class FallHead:
  """p(fall on this step | the model's hidden state after predicting it).

  Attributes:
    w: [F] weights on the standardised features.
    b: [] bias.
    mean, std: [F] the features' standardisation (from the fit's windows).
    num_members: K of the model it was fit on (1: a single model).
    ensemble: whether that model was an ``EnsembleModel`` (its hidden state
      has a leading member axis, even at K = 1). A head is refused for a
      model of another shape.
    model_id: :func:`model_fingerprint` of that model ('' if unknown): a
      head is refused for another model of the same shape too, whose hidden
      states mean something else.
  """

  w: jax.Array
  b: jax.Array
  mean: jax.Array
  std: jax.Array
  num_members: int = struct.field(pytree_node=False, default=1)
  ensemble: bool = struct.field(pytree_node=False, default=False)
  model_id: str = struct.field(pytree_node=False, default='')

  def logit(self, hidden: dict[str, jax.Array]) -> jax.Array:
    """The fall logit of a hidden state ([...] for leading dims [...])."""
    return linear_logit(features(hidden, self.ensemble), self.mean,
                        self.std, self.w, self.b)

  def prob(self, hidden: dict[str, jax.Array]) -> jax.Array:
    """The fall probability, in (0, 1), shape of the hidden's batch."""
    return jax.nn.sigmoid(self.logit(hidden))

  def describe(self) -> dict[str, Any]:
    """What a JSON record says of the head (its arrays stay in its file)."""
    return {'fall_head': True, 'features': int(self.w.shape[0]),
            'num_members': self.num_members, 'ensemble': self.ensemble}

  def save(self, path: str, record: dict[str, Any] | None = None) -> str:
    """Writes the head (and its fit record) to an .npz file."""
    meta = json.dumps({'num_members': self.num_members,
                       'ensemble': self.ensemble, 'model_id': self.model_id,
                       'record': record or {}})
    tmp = path + '.tmp.npz'
    np.savez(tmp, w=np.asarray(self.w), b=np.asarray(self.b),
             mean=np.asarray(self.mean), std=np.asarray(self.std),
             meta=np.asarray(meta))
    os.replace(tmp, path)
    return path

  @classmethod
  def load(cls, path: str) -> 'FallHead':
    with np.load(path) as f:
      meta = json.loads(str(f['meta']))
      return cls(w=jnp.asarray(f['w']), b=jnp.asarray(f['b']),
                 mean=jnp.asarray(f['mean']), std=jnp.asarray(f['std']),
                 num_members=int(meta['num_members']),
                 ensemble=bool(meta['ensemble']),
                 model_id=str(meta.get('model_id', '')))

  @staticmethod
  def record_of(path: str) -> dict[str, Any]:
    """The fit record saved with a head."""
    with np.load(path) as f:
      return json.loads(str(f['meta']))['record']

  def check(self, self_model) -> None:
    """Raises ValueError if this head was fit on another shape of model."""
    k = int(getattr(self_model, 'num_members', 1))
    size = feature_size(self_model)
    if (k, _is_ensemble(self_model), size) != (
        self.num_members, self.ensemble, self.w.shape[0]):
      raise ValueError(
          f'this fall head was fit on a model of {self.num_members} '
          f'member(s) and {self.w.shape[0]} features; this model has {k} and '
          f'{size}: fit a head for it (fit_fall_head)')
    if self.model_id and self.model_id != model_fingerprint(self_model):
      raise ValueError('this fall head was fit on another self-model (its '
                       'params differ): fit a head for this one '
                       '(fit_fall_head)')


def model_fingerprint(self_model) -> str:
  """A short hash of a self-model's params (which model a head reads)."""
  import hashlib
  h = hashlib.sha256()
  for leaf in jax.tree_util.tree_leaves(self_model.params):
    h.update(np.ascontiguousarray(np.asarray(leaf)).tobytes())
  return h.hexdigest()[:16]


def linear_logit(x: jax.Array, mean: jax.Array, std: jax.Array,
                 w: jax.Array, b: jax.Array) -> jax.Array:
  """The head's logit of standardised features.

  Args:
    x: [..., F] features.
    mean, std: [F] their standardisation.
    w: [F] one head's weights (logits [...]) or [L, F] several heads'
      (logits [..., L]).
    b: [] or [L] the bias(es).
  """
  return ((x - mean) / std) @ w.T + b


def _is_ensemble(self_model) -> bool:
  return hasattr(self_model, 'predict_members')


def feature_size(self_model) -> int:
  """F: every member's GRU state and state estimate."""
  c = self_model.config
  return int(getattr(self_model, 'num_members', 1)) * (c.hidden_size +
                                                       c.state_size)


def features(hidden: dict[str, jax.Array], ensemble: bool) -> jax.Array:
  """[..., F] features of a hidden state: {'gru': [..., H], 'state':
  [..., D]}, with a leading member axis [K, ...] for an ensemble, whose
  members' features are concatenated."""
  x = jnp.concatenate([hidden['gru'], hidden['state']], axis=-1)
  if ensemble:
    x = jnp.moveaxis(x, 0, -2)               # [..., K, H + D]
    x = x.reshape(x.shape[:-2] + (-1,))
  return x


def open_loop_features(self_model, s0: jax.Array, actions: jax.Array
                       ) -> jax.Array:
  """The head's features along open loops, as the model env steps them.

  Args:
    s0: [B, D] real first states, raw units.
    actions: [B, T, A].

  Returns:
    [B, T, F]: the features after predicting each step 1..T.
  """
  ensemble = _is_ensemble(self_model)
  h = self_model.observe(self_model.init_hidden(s0.shape[:-1]), s0)

  def step(h, a):
    h, _ = self_model.predict(h, a)
    return h, features(h, ensemble)

  _, xs = jax.lax.scan(step, h, jnp.moveaxis(actions, 1, 0))
  return jnp.moveaxis(xs, 0, 1)


@dataclasses.dataclass(frozen=True)
class FallHeadConfig:
  """How the head is fit.

  Attributes:
    seq_len: open-loop window length (the model env's episodes run longer;
      the hidden state's statistics settle within a few tens of steps).
    batch_size: windows per update.
    steps: Adam updates.
    learning_rate: Adam's.
    l2: weight on |w|^2, or several weights: one head is fit per weight
      (side by side, on the same windows) and the one with the lowest
      cross-entropy on half of the held-out windows is kept, its record
      taken on the other half. With K members' features a head overfits,
      and how much depends on K: on ant's K = 3 heading-frame CPU fit the
      held-out cross-entropy was 2 % above a constant's at 1e-4, 4 % below
      at 1e-3 and 9 % below at 1e-2 (AUC 0.71, 0.72, 0.73; session 58); on
      a K = 5 GPU fit, 1e-2 was 4 % above a constant's (AUC 0.61, session
      59). So no one weight is the default.
    stat_windows: windows of the standardisation's statistics.
    val_windows: at most this many validation windows for the record.
    seed: window draws.
  """

  seq_len: int = 50
  batch_size: int = 256
  steps: int = 1500
  learning_rate: float = 1e-2
  l2: float | tuple[float, ...] = (1e-3, 1e-2, 1e-1, 1.0)
  stat_windows: int = 1024
  val_windows: int = 2048
  seed: int = 0

  @classmethod
  def tiny(cls, seq_len: int) -> 'FallHeadConfig':
    """Smoke-test sizes (seconds on a CPU) for a fit of ``seq_len``-step
    windows."""
    return cls(seq_len=min(cls.seq_len, seq_len), batch_size=32, steps=20,
               stat_windows=64, val_windows=64)


def _windows(dataset, n: int, rng: np.random.Generator, count: int | None):
  starts = all_starts(dataset, n)
  if not len(starts):
    raise ValueError(f'no window of {n} steps in the data (rows of '
                     f'{dataset.steps_per_env} steps): lower seq_len')
  if count is not None and count < len(starts):
    starts = starts[rng.choice(len(starts), count, replace=False)]
  s0, acts, _ = dataset.windows(starts, n)
  labels = np.stack([dataset.terminated[e, t:t + n] for e, t in starts])
  mask = np.asarray(data_lib.window_mask(dataset.dones, starts, n))
  return s0, acts, labels.astype(np.float32), mask.astype(np.float32)


def _auc(score: np.ndarray, label: np.ndarray) -> float | None:
  pos = label > 0.5
  npos, nneg = int(pos.sum()), int((~pos).sum())
  if not npos or not nneg:
    return None
  ranks = np.empty(len(score))
  ranks[np.argsort(score, kind='stable')] = np.arange(1, len(score) + 1)
  return float((ranks[pos].sum() - npos * (npos + 1) / 2) / (npos * nneg))


def fit_fall_head(self_model, train, val=None,
                  config: FallHeadConfig = FallHeadConfig()
                  ) -> tuple[FallHead, dict[str, Any]]:
  """Fits the fall head of a frozen self-model (single or ensemble).

  Args:
    self_model: the fitted ``SelfModel`` or ``EnsembleModel``.
    train: the ``Dataset`` it was fit on (its falls are the labels).
    val: held-out data for the record (None: no held-out figures).
    config: the fit's settings.

  Returns:
    (the head, a record: the falls' rate per counted step, the held-out
    AUC, cross-entropy against a constant at the base rate, mean predicted
    probability and its mean at the falls; with several l2 weights, the
    chosen 'l2' and every weight's selection cross-entropy 'l2_val_bce').

  Raises:
    ValueError: no fall in the training windows, or several l2 weights and
      no ``val`` to choose among them on.
  """
  n = config.seq_len
  l2s = tuple(float(v) for v in np.atleast_1d(config.l2))
  if len(l2s) > 1 and val is None:
    raise ValueError(f'choosing the l2 weight among {l2s} needs held-out '
                     'data (val), or give one weight')
  rng = np.random.default_rng(config.seed)
  # The model and the data go in as arguments, not as closed-over
  # constants that XLA would fold into the program.
  jfeats = jax.jit(open_loop_features)
  feats = lambda s0, a: jfeats(self_model, s0, a)  # noqa: E731
  k = int(getattr(self_model, 'num_members', 1))
  # Standardisation from a first draw of windows, counted steps only.
  s0, acts, y, m = _windows(train, n, rng, config.stat_windows)
  x = np.asarray(feats(jnp.asarray(s0), jnp.asarray(acts)))
  xc = x[m > 0]
  mean, std = xc.mean(0), xc.std(0) + 1e-6
  rate = float((y * m).sum() / max(m.sum(), 1))
  if rate <= 0:
    raise ValueError('no fall in the training windows: nothing to learn '
                     '(a robot that never falls needs no fall head)')
  starts = jnp.asarray(all_starts(train, n))
  arrays = tuple(jnp.asarray(a) for a in (train.obs, train.actions,
                                          train.next_obs, train.dones,
                                          train.terminated))
  mean_j, std_j = jnp.asarray(mean), jnp.asarray(std)
  # One head per l2 weight, [L, F] and [L]: each one's loss depends on its
  # own parameters only, so the summed loss's gradient (and Adam's
  # elementwise step) is each head's own.
  num_l2 = len(l2s)
  params = {'w': jnp.zeros((num_l2,) + mean.shape, jnp.float32),
            'b': jnp.full((num_l2,), np.log(rate / (1 - rate)), jnp.float32)}
  l2_j = jnp.asarray(l2s, jnp.float32)
  opt = optax.adam(config.learning_rate)

  def loss_fn(p, x, y, m):
    z = linear_logit(x, mean_j, std_j, p['w'], p['b'])      # [B, n, L]
    bce = optax.sigmoid_binary_cross_entropy(z, y[..., None])
    data = (bce * m[..., None]).sum((0, 1)) / jnp.maximum(m.sum(), 1)
    each = data + l2_j * jnp.sum(p['w'] ** 2, axis=-1)      # [L]
    return jnp.sum(each), each

  @jax.jit
  def update(p, opt_state, key, model, arrays, starts):
    obs, actions, next_obs, dones, term = arrays
    idx = jax.random.randint(key, (config.batch_size,), 0, starts.shape[0])
    st = starts[idx]
    s0, a, _ = data_lib.gather_windows(obs, actions, next_obs, st, n)
    y = jax.vmap(lambda s: jax.lax.dynamic_slice_in_dim(
        term[s[0]], s[1], n))(st).astype(jnp.float32)
    m = data_lib.window_mask(dones, st, n).astype(jnp.float32)
    x = jax.lax.stop_gradient(open_loop_features(model, s0, a))
    (_, loss), g = jax.value_and_grad(loss_fn, has_aux=True)(p, x, y, m)
    u, opt_state = opt.update(g, opt_state, p)
    return optax.apply_updates(p, u), opt_state, loss

  opt_state = opt.init(params)
  key = jax.random.PRNGKey(config.seed)
  for _ in range(config.steps):
    key, sub = jax.random.split(key)
    params, opt_state, loss = update(params, opt_state, sub, self_model,
                                     arrays, starts)
  record: dict[str, Any] = {'config': dataclasses.asdict(config),
                            'train_fall_rate': rate,
                            'num_members': k}
  eps = 1e-7

  def bce(q, yv):
    q = np.clip(q, eps, 1 - eps)
    return float(-(yv * np.log(q) + (1 - yv) * np.log(1 - q)).mean())

  def logits(x, i):
    return np.asarray(linear_logit(x, mean_j, std_j, params['w'][i],
                                   params['b'][i]))

  chosen = 0
  if val is not None:
    s0, acts, y, m = _windows(val, n, rng, config.val_windows)
    x = np.asarray(feats(jnp.asarray(s0), jnp.asarray(acts)))
    if num_l2 > 1:
      # Choose on the even windows, report on the odd ones: the record's
      # figures are then not those the choice was made on.
      sel = (m[0::2] > 0)
      scores = [bce(1 / (1 + np.exp(-logits(x[0::2], i)[sel])),
                    y[0::2][sel]) for i in range(num_l2)]
      chosen = int(np.argmin(scores))
      record['l2_val_bce'] = {f'{v:g}': sc for v, sc in zip(l2s, scores)}
      x, y, m = x[1::2], y[1::2], m[1::2]
    z = logits(x, chosen)[m > 0]
    yv = y[m > 0]
    p = 1 / (1 + np.exp(-z))
    vrate = float(yv.mean())
    record.update({
        'val_fall_rate': vrate, 'val_auc': _auc(z, yv),
        'val_bce': bce(p, yv),
        'val_bce_constant': bce(np.full_like(p, rate), yv),
        'val_mean_prob': float(p.mean()),
        'val_prob_at_falls': (float(p[yv > 0.5].mean()) if (yv > 0.5).any()
                              else None),
        'val_steps': int(len(yv))})
  # The last batch's loss (cross-entropy + l2 term) of the kept head.
  record.update(l2=l2s[chosen], train_loss=float(loss[chosen]))
  head = FallHead(w=params['w'][chosen], b=params['b'][chosen], mean=mean_j,
                  std=std_j, num_members=k, ensemble=_is_ensemble(self_model),
                  model_id=model_fingerprint(self_model))
  return head, record


def fit_and_save(self_model, train, val, config: FallHeadConfig, path: str
                 ) -> tuple[FallHead, dict[str, Any]]:
  """:func:`fit_fall_head`, timed ('fit_s' in the record), written to
  ``path`` with its record."""
  t0 = time.perf_counter()
  head, record = fit_fall_head(self_model, train, val, config)
  record['fit_s'] = time.perf_counter() - t0
  head.save(path, record)
  return head, record


def load_or_fit(path: str, self_model, train, val=None,
                config: FallHeadConfig = FallHeadConfig()
                ) -> tuple[FallHead, dict[str, Any]]:
  """The head at ``path`` (checked against ``self_model``), else one fit on
  ``train`` and written there.

  Raises:
    FileNotFoundError: no file and no ``train`` data to fit on.

  Returns:
    (the head, its record, with 'cached': whether it was read from ``path``).
  """
  if os.path.exists(path):
    head = FallHead.load(path)
    head.check(self_model)
    return head, dict(FallHead.record_of(path), cached=True)
  if train is None:
    raise FileNotFoundError(f'no fall head at {path}, and no data to fit '
                            'one on')
  head, record = fit_and_save(self_model, train, val, config, path)
  return head, dict(record, cached=False)
