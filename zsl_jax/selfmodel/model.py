"""The self-model: a recurrent simulator of one robot's sensor state.

Usage::

  model = SelfModel.create(config, rng, normalizer)   # or SelfModel.load(dir)
  h = model.init_hidden(batch_shape=(B,))
  h = model.observe(h, state)              # fold in a real observation
  h, next_state = model.predict(h, action) # imagine one step ahead
  states = model.imagine(states0, actions) # open loop, [B, T, D]

``SelfModel`` is a pytree (params, normaliser and linear baseline are leaves,
the config is static), so it can be closed over or passed into ``jit`` and
``vmap``; all methods are pure and work for any leading batch shape.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable

import jax
import jax.numpy as jnp
from flax import struct

from zsl_jax.selfmodel.networks import SelfModelNet
from zsl_jax.selfmodel.normalizer import Normalizer

Hidden = dict[str, jax.Array]


@dataclasses.dataclass(frozen=True)
class SelfModelConfig:
  """Sizes and the output form of a self-model.

  The data fields (robot .. action_size) may be left at their defaults when
  passed to ``fit``: it fills them in from the dataset.

  Attributes:
    robot: robot name (``meta['robot']`` of the data).
    sensor_names: one name per state dimension.
    state_size: D.
    action_size: A.
    hidden_size: GRU width (corrector and predictor).
    decoder_layers: decoder hidden widths (ReLU), then a linear D output.
    predict_delta: the decoder outputs the change from the last state
      estimate (scaled by the data's change std) instead of the state itself.
      Off by default, by measurement (normalised open-loop MSE on held-out
      rows at 1 / 10 / 50 / 100 steps; CPU, hidden 64, decoder 64, seq_len
      50, batch 64, 25 batches an epoch, 40 epochs, seed 0):

      * hopper random data, 20,000 tuples (50 rows, 401 episodes):
        delta 0.0101 / 0.113 / 0.512 / 1.94, state 0.0195 / 0.111 / 0.395 /
        1.39 (best validation L_seq 0.171 vs 0.153; "stays" 0.049 / 0.73 /
        2.52 / 2.97, linear 0.0074 / 0.165 / 2.04 / 8.95).
      * the same data, other validation rows, seed 1, 80 epochs: delta
        0.0084 / 0.088 / 0.756 / 1.55, state 0.0117 / 0.078 / 0.373 / 0.44
        (best validation L_seq 0.183 vs 0.116). Few random hopper episodes
        last 100 steps: the 100-step figures rest on a handful of windows.
      * the tests' linear system (hidden 32, 60 epochs): delta 0.227 /
        0.322 / 1.29, state 0.022 / 0.0016 / 0.0010 ("stays" 2.2 / 2.2 /
        2.5).

      Changes win the first step (the anchor carries the state), but their
      errors integrate over the open loop; predicting the state is better
      from 10 steps on, which is what imagined rollouts need.
    prior_scale: beta of a randomized prior function per model (see
      ``SelfModelNet``): a fixed random decoder whose output, times beta, is
      added to the trained one's. In an ensemble each member draws its own
      prior, so the members differ where the data did not make them cancel
      it; for members that agree where they are all wrong (humanoid, RESULTS
      "Bootstrapped members"; at beta 1 it moved them apart a little, not
      enough: RESULTS "Randomized prior functions"). 0 (default): none.
  """

  robot: str = ''
  sensor_names: tuple[str, ...] = ()
  state_size: int = 0
  action_size: int = 0
  hidden_size: int = 256
  decoder_layers: tuple[int, ...] = (256,)
  predict_delta: bool = False
  prior_scale: float = 0.0

  def __post_init__(self):
    # Lists from JSON or a user become tuples, so the config stays hashable
    # (it is static pytree metadata).
    object.__setattr__(self, 'sensor_names', tuple(self.sensor_names))
    object.__setattr__(self, 'decoder_layers',
                       tuple(int(w) for w in self.decoder_layers))
    if self.prior_scale < 0:
      raise ValueError(f'prior_scale must be >= 0, got {self.prior_scale}')
    if self.hidden_size < 1:
      raise ValueError(f'hidden_size must be positive, got {self.hidden_size}')
    if self.sensor_names and self.state_size and len(
        self.sensor_names) != self.state_size:
      raise ValueError(f'{len(self.sensor_names)} sensor names for '
                       f'state_size {self.state_size}')

  def to_dict(self) -> dict[str, Any]:
    d = dataclasses.asdict(self)
    d['sensor_names'] = list(self.sensor_names)
    d['decoder_layers'] = list(self.decoder_layers)
    return d

  @classmethod
  def from_dict(cls, d: dict[str, Any]) -> 'SelfModelConfig':
    names = {f.name for f in dataclasses.fields(cls)}
    return cls(**{k: v for k, v in d.items() if k in names})

  def for_data(self, robot: str, sensor_names, state_size: int,
               action_size: int) -> 'SelfModelConfig':
    """This config with the data fields filled in; refuses a mismatch."""
    want = dict(robot=robot, sensor_names=tuple(sensor_names),
                state_size=int(state_size), action_size=int(action_size))
    for k, v in want.items():
      mine = getattr(self, k)
      if mine and mine != v:
        raise ValueError(f'model config has {k}={mine!r} but the data has '
                         f'{v!r}')
    return dataclasses.replace(self, **want)

  @property
  def net(self) -> SelfModelNet:
    return SelfModelNet(hidden_size=self.hidden_size,
                        decoder_layers=self.decoder_layers,
                        state_size=self.state_size,
                        prior_scale=float(self.prior_scale))


@struct.dataclass
class SelfModel:
  """A trained (or random) self-model of one robot.

  Attributes:
    params: flax params of :class:`SelfModelNet`.
    normalizer: state statistics of the training data.
    linear: [D + A + 1, D] least-squares one-step model in normalised units
      (the ``evaluate`` baseline), or None if never fitted.
    config: sizes (static).
  """

  params: Any
  normalizer: Normalizer
  linear: jax.Array | None = None
  config: SelfModelConfig = struct.field(pytree_node=False,
                                         default=SelfModelConfig())

  # -- construction -----------------------------------------------------------
  @classmethod
  def create(cls, config: SelfModelConfig, rng: jax.Array,
             normalizer: Normalizer | None = None) -> 'SelfModel':
    """A randomly initialised model.

    Args:
      config: sizes; its data fields (state_size, action_size) must be set.
      rng: init key.
      normalizer: state statistics; identity if None.

    Returns:
      The model.
    """
    if config.state_size < 1 or config.action_size < 1:
      raise ValueError('config.state_size and config.action_size must be set '
                       '(use SelfModelConfig.for_data)')
    params = init_params(config, rng)
    if normalizer is None:
      normalizer = Normalizer.identity(config.state_size)
    return cls(params=params, normalizer=normalizer, config=config)

  @classmethod
  def load(cls, path: str) -> 'SelfModel':
    """Loads a model written by :meth:`save` or by ``fit(out_dir=path)``.

    Raises:
      ValueError: the folder holds an ensemble (load that with
        ``zsl_jax.selfmodel.load`` or ``EnsembleModel.load``).
    """
    from zsl_jax.selfmodel import checkpoints
    model = checkpoints.load_model(path)
    if not isinstance(model, cls):
      raise ValueError(f'{path} holds an ensemble of {model.num_members} '
                       'self-models; load it with zsl_jax.selfmodel.load or '
                       'EnsembleModel.load')
    return model

  def save(self, path: str) -> str:
    """Writes the model (orbax) under ``path``; returns the folder written."""
    from zsl_jax.selfmodel import checkpoints
    return checkpoints.save_model(path, self)

  # -- one step ---------------------------------------------------------------
  def init_hidden(self, batch_shape: tuple[int, ...] = ()) -> Hidden:
    """The null hidden state.

    Returns:
      ``{'gru': [*batch_shape, H], 'state': [*batch_shape, D]}``: the GRU
      state and the last state estimate (normalised; the anchor of
      predicted changes).
    """
    batch_shape = tuple(batch_shape)
    return {
        'gru': jnp.zeros(batch_shape + (self.config.hidden_size,),
                         jnp.float32),
        'state': jnp.zeros(batch_shape + (self.config.state_size,),
                           jnp.float32),
    }

  def observe(self, h: Hidden, state: jax.Array) -> Hidden:
    """Corrector: folds a real observation into the hidden state.

    Args:
      h: hidden state, leading dims [...].
      state: [..., D] observed sensor state, raw units.

    Returns:
      The corrected hidden state.
    """
    return observe_n(self.config, self.params, h,
                     self.normalizer.normalize(state.astype(jnp.float32)))

  def predict(self, h: Hidden, action: jax.Array
              ) -> tuple[Hidden, jax.Array]:
    """Predictor + decoder: one imagined step.

    Args:
      h: hidden state, leading dims [...].
      action: [..., A] action in [-1, 1] (clipped to it: the data never
        leaves that box).

    Returns:
      (next hidden state, [..., D] predicted next state in raw units).
    """
    h, s = predict_n(self.config, self.params, self.normalizer, h,
                     action.astype(jnp.float32))
    return h, self.normalizer.denormalize(s)

  def reconstruct(self, h: Hidden) -> jax.Array:
    """The decoded state of a corrected hidden state, [..., D] raw units."""
    return self.normalizer.denormalize(
        reconstruct_n(self.config, self.params, self.normalizer, h))

  @property
  def num_members(self) -> int:
    """1: a single model (an ``EnsembleModel`` has K)."""
    return 1

  # -- open loop --------------------------------------------------------------
  def imagine_normalized(self, s0: jax.Array, actions: jax.Array
                         ) -> jax.Array:
    """Open loop in normalised units: s0 [..., D], actions [..., T, A] ->
    [..., T, D] (what ``evaluate`` scores; an ensemble gives its mean)."""
    return imagine_n(self.config, self.params, self.normalizer, s0, actions)

  def imagine(self, states0: jax.Array, actions: jax.Array) -> jax.Array:
    """Open-loop prediction from a first state.

    Args:
      states0: [B, D] S_0, raw units (any leading dims).
      actions: [B, T, A] actions A_1..A_T.

    Returns:
      [B, T, D] predicted S_1..S_T, raw units.
    """
    return self.normalizer.denormalize(imagine_n(
        self.config, self.params, self.normalizer,
        self.normalizer.normalize(states0.astype(jnp.float32)),
        actions.astype(jnp.float32)))

  def rollout(self, policy_fn: Callable[[jax.Array, jax.Array], jax.Array],
              states0: jax.Array, horizon: int, rng: jax.Array
              ) -> tuple[jax.Array, jax.Array]:
    """Runs a policy inside the model, open loop.

    Args:
      policy_fn: ``(obs [B, D], rng) -> action [B, A]``; obs in raw units.
      states0: [B, D] first states, raw units.
      horizon: T steps (static).
      rng: key; split once per step for the policy.

    Returns:
      (states [B, T, D] predicted S_1..S_T, actions [B, T, A] taken).
    """
    h = self.observe(self.init_hidden(states0.shape[:-1]), states0)

    def step(carry, key):
      h, obs = carry
      action = policy_fn(obs, key)
      h, obs = self.predict(h, action)
      return (h, obs), (obs, action)

    _, (states, actions) = jax.lax.scan(
        step, (h, states0.astype(jnp.float32)),
        jax.random.split(rng, horizon))
    return jnp.moveaxis(states, 0, -2), jnp.moveaxis(actions, 0, -2)

  def evaluate(self, dataset, **kwargs) -> dict[str, Any]:
    """Open-loop error vs horizon next to baselines; see
    :func:`zsl_jax.selfmodel.evaluation.evaluate`."""
    from zsl_jax.selfmodel import evaluation
    return evaluation.evaluate(self, dataset, **kwargs)


# -- pure functions on params, normalised units (used by the losses) ----------
def init_params(config: SelfModelConfig, rng: jax.Array):
  net = config.net
  return net.init(rng, jnp.zeros((1, config.hidden_size)),
                  jnp.zeros((1, config.state_size)),
                  jnp.zeros((1, config.action_size)))['params']


def observe_n(config: SelfModelConfig, params, h: Hidden, s: jax.Array
              ) -> Hidden:
  """Corrector on a normalised state s: [..., D]."""
  gru = config.net.apply({'params': params}, h['gru'], s,
                         method=SelfModelNet.correct)
  # The observation becomes the anchor that predicted changes add to.
  return {'gru': gru, 'state': s}


def _decode(config, params, normalizer, h: Hidden, gru: jax.Array):
  out = config.net.apply({'params': params}, gru, method=SelfModelNet.decode)
  if config.predict_delta:
    return h['state'] + out * normalizer.delta_std
  return out


def reconstruct_n(config, params, normalizer, h: Hidden) -> jax.Array:
  """Decoded corrected hidden state, normalised [..., D]."""
  return _decode(config, params, normalizer, h, h['gru'])


def predict_n(config, params, normalizer, h: Hidden, action: jax.Array
              ) -> tuple[Hidden, jax.Array]:
  """Predictor + decoder; returns (h, normalised next state [..., D])."""
  action = jnp.clip(action, -1.0, 1.0)
  gru = config.net.apply({'params': params}, h['gru'], action,
                         method=SelfModelNet.advance)
  s = _decode(config, params, normalizer, h, gru)
  return {'gru': gru, 'state': s}, s


def imagine_n(config, params, normalizer, s0: jax.Array, actions: jax.Array
              ) -> jax.Array:
  """Open loop in normalised units: s0 [..., D], actions [..., T, A] ->
  [..., T, D]."""
  lead = s0.shape[:-1]
  h = {'gru': jnp.zeros(lead + (config.hidden_size,), jnp.float32),
       'state': jnp.zeros(lead + (config.state_size,), jnp.float32)}
  h = observe_n(config, params, h, s0)

  def step(h, a):
    return predict_n(config, params, normalizer, h, a)

  _, states = jax.lax.scan(step, h, jnp.moveaxis(actions, -2, 0))
  return jnp.moveaxis(states, 0, -2)
