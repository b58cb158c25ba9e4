"""The self-model as a brax ``Env``: PPO steps a learned model, not physics.

``ModelEnv`` is the paper's "look into the future" environment. ``reset``
draws a *real* initial sensor state (MJX's reset distribution, or the fresh
starts of a random dataset) and runs the self-model's corrector on it; each
``step`` runs the predictor and decoder open loop and returns the predicted
sensor state as the observation. Reward and done come from the very same
``envs.reward_and_done`` that scores the real robot, so any registered task
trains in the model with no new data and no retraining of the model.

The self-model's hidden state lives in ``pipeline_state`` (not in ``info``)
because brax's ``AutoResetWrapper`` restores ``pipeline_state`` and ``obs``
from the first reset when an episode ends, while ``info`` carries over.

With an ensemble (``EnsembleModel``) every member steps its own open loop
from the same real start and the same actions, and the options below act on
their *disagreement*: the mean over the state dimensions of the standard
deviation across members of the normalised predictions (0 where they agree;
about the size of a one-step error in units of each dimension's spread where
they do not):

* ``member``: whose prediction is the observation. 'mean': the members'
  mean. 'episode': one member drawn per episode (PETS' TS-inf). 'step': one
  drawn per step (TS-1; the members keep their own hidden states, since
  they were trained as open loops from a corrector step on a *real* state,
  never on another member's prediction).
* ``disagreement_penalty``: reward -= coef * disagreement (MOPO); with
  ``penalty_floor`` f, reward -= coef * max(0, disagreement - f): only the
  disagreement above the data's own level is charged. A penalty on all of
  it makes every step cost, so a policy that ends its episode early (falls)
  pays less: walker2d's and humanoid's policies learnt to fall under it.
* ``reward_penalty``: reward -= coef * the std across members of the
  task reward each member's own prediction earns (a lower confidence bound
  on the reward itself: mean - coef * std for a mean-member walk). The
  disagreement above averages over every state dimension, so on a robot
  whose joints the members agree on, their spread on the one column the
  task pays for (ant's forward velocity) is diluted; this charges exactly
  the uncertainty PPO can exploit.
* ``disagreement_threshold``: the episode ends where the disagreement passes
  it, with reward ``-halt_penalty`` for that step (MOReL's absorbing state).
* ``dataset_starts``: this fraction of episodes starts from a state of the
  dataset (any state the model was fit on), the rest from real resets.

Four options need no ensemble:

* ``fall_head``: a :class:`~zsl_jax.selfmodel.fall_head.FallHead` fit on
  this model; each step the episode also ends, as a fall, with the head's
  probability given the model's hidden state. A squared-error model
  predicts the mean future, and the mean of many chaotic falls is no fall
  (ant's forecasts never fell, session 58); the head keeps the falls'
  rate and, where the hidden state tells them, their timing. The draw uses
  the env's key; ``fall_penalty`` charges these falls too.

* ``reanchor_every``: every this many steps the model restarts from its own
  prediction, as from a real state: the hidden state becomes the
  corrector's reading of the predicted observation (an ensemble's members
  all read the observation the env returned), so no open loop runs longer
  than this. The self-model is fit on windows of ``seq_len`` steps (25 or
  100) from a corrector step on a real state, and PPO under the MOPO-style
  setting trains on 20-step episodes from dataset states; a 200-step
  forecast is an open loop of a length the model never saw. This forecasts
  the same policy as a chain of the model's short open loops instead. It
  uses no real state beyond the episode's start.

* ``fall_penalty``: reward -= this on the step where the model's robot
  falls (the episode still ends there). Under a disagreement penalty every
  step costs, so an early fall pays; a fall cost of about the penalty a
  whole model episode would charge makes it not pay.
* ``fall_margin``: (height m, pitch rad) by which the model's fall rule is
  stricter than the robot's: a predicted state ends the episode once it is
  that close to the healthy range's edges (hopper's z > 0.8, |pitch| < 1
  becomes z > 0.9, |pitch| < 0.7 for (0.1, 0.3)). PPO drives policies to
  the edge of the fall rule, where a model's small error decides on which
  side of it the real robot ends; the margin keeps them off that edge.
  Rewards are unchanged, and the real env keeps the robot's own rule.

The per-episode member lives in ``pipeline_state`` with a step counter, and
is drawn afresh at an episode's first step (counter 0), so an auto-reset
episode gets a new one rather than the first reset's. The random stream
lives in ``info['model_key']``, where it is meant to carry across episodes.
brax's auto-reset restarts every env slot from its *first* start forever;
for ``dataset_starts`` the model env therefore redraws the restart target
(brax's ``info['first_obs']`` / ``info['first_pipeline_state']``) every
step, so every episode, not only the first, may start from the dataset.
With a single ``SelfModel`` and the default options nothing of this runs:
the env steps exactly as it always did.

Example::

  model = SelfModel.load('runs/ant/model')
  env = ModelEnv(model, 'ant', task='jump')
  state = jax.jit(env.reset)(jax.random.PRNGKey(0))
  state = jax.jit(env.step)(state, jnp.zeros(env.action_size))
"""

from __future__ import annotations

import dataclasses
from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from brax.envs import base as brax_base
from flax import struct

from zsl_jax import envs as envs_lib
from zsl_jax.selfmodel import ensemble as ensemble_lib

RESETS = ('mjx', 'dataset')
MEMBERS = ('mean', 'episode', 'step')


@struct.dataclass
class ModelPipelineState:
  """What the model env carries between steps (brax's ``pipeline_state``).

  Attributes:
    hidden: the self-model's opaque hidden state pytree.
    position: [3] dead-reckoned base position (x, y from the predicted
      velocities times dt, z as predicted): the model has no absolute x-y
      sensor, and this gives the same ``x_position`` metric as the real env.
      With heading-frame velocities (``vel_fwd``, ``vel_side``) x and y are
      the distances along and across the heading (odometry; the model has
      no yaw to turn them into world axes).
    member: [] int32, the ensemble member stepping this episode
      (``member='episode'``; the last drawn one for 'step'; 0 otherwise).
    steps: [] int32, model steps taken in this episode (0 right after a
      reset or an auto-reset restore: the cue to draw a new member).
  """

  hidden: Any
  position: jax.Array
  member: jax.Array
  steps: jax.Array


def check_compatible(self_model, robot: envs_lib.RobotConfig,
                     spec: envs_lib.SensorSpec, action_size: int) -> None:
  """Raises a clear ValueError when a self-model does not fit a robot.

  Args:
    self_model: a ``SelfModel`` (anything with ``.config.robot``,
      ``.config.sensor_names``, ``.config.state_size``, ``.config.action_size``).
    robot: the robot it must model.
    spec: that robot's sensor spec.
    action_size: that robot's action size.
  """
  cfg = self_model.config
  spec.require('the self-model', cfg.robot, cfg.sensor_names,
               'fit the model again')
  if int(cfg.state_size) != spec.size or int(cfg.action_size) != action_size:
    raise ValueError(
        f'the self-model maps {cfg.state_size} states / {cfg.action_size} '
        f'actions, {robot.name} has {spec.size} / {action_size}')


def initial_states(dataset) -> np.ndarray:
  """The fresh episode starts of a random dataset.

  Row starts (``obs[:, 0]``) and the state after every done transition
  (``obs[e, t + 1]`` where ``dones[e, t]``) are real reset draws.

  Args:
    dataset: a ``zsl_jax.data.Dataset``.

  Returns:
    [N, D] float32 initial sensor states.
  """
  starts = [dataset.obs[:, 0]]
  e, t = np.nonzero(dataset.dones[:, :-1])
  if len(e):
    starts.append(dataset.obs[e, t + 1])
  return np.concatenate(starts, axis=0).astype(np.float32)


def disagreement_excess(disagreement, floor: float = 0.0):
  """What the disagreement penalty charges: max(0, disagreement - floor).

  Args:
    disagreement: the members' disagreement, any shape (jax or numpy).
    floor: ``penalty_floor``; 0 charges all of it.

  Returns:
    An array of the disagreement's shape.
  """
  return jnp.maximum(disagreement - floor, 0.0) if floor else disagreement


def check_fall_margin(margin: Sequence[float]) -> tuple[float, float]:
  """(height, pitch) as floats; ValueError unless two numbers >= 0."""
  values = tuple(float(v) for v in margin)
  if len(values) != 2 or not all(v >= 0 for v in values):
    raise ValueError('fall_margin must be two numbers >= 0 (height, pitch), '
                     f'got {margin!r}')
  return values


def narrowed_fall_rule(robot: envs_lib.RobotConfig, height: float,
                       pitch: float) -> envs_lib.RobotConfig:
  """``robot`` with its healthy z and pitch ranges narrowed at finite ends.

  Raises:
    ValueError: a margin leaves an empty range.
  """
  def narrow(bounds, m, what):
    lo, hi = bounds
    if np.isfinite(lo):
      lo += m
    if np.isfinite(hi):
      hi -= m
    if not lo < hi:
      raise ValueError(f'fall_margin {m} leaves no healthy {what} for '
                       f'{robot.name} (range {bounds})')
    return (float(lo), float(hi))
  if not (height or pitch):
    return robot
  return dataclasses.replace(
      robot, healthy_z=narrow(robot.healthy_z, height, 'height'),
      healthy_pitch=narrow(robot.healthy_pitch, pitch, 'pitch'))


class ModelEnv(brax_base.Env):
  """A robot's task, simulated by its self-model (brax ``Env`` contract).

  Args:
    self_model: a ``zsl_jax.selfmodel.SelfModel`` of this robot.
    robot: robot name (or ``RobotConfig``) the model was fit on.
    task: any name in ``envs.TASKS`` (registered before this call or not:
      the function is looked up here once).
    reset: 'mjx' draws initial states from the robot's MJX reset
      distribution; 'dataset' draws them from ``dataset``'s episode starts
      (no physics at all in the loop).
    dataset: a ``Dataset`` of the same robot, for ``reset='dataset'``.
    n_frames: the robot's control period, as for ``envs.make``; only ``dt``
      (for the dead-reckoned position) and the reset draws depend on it.
    member: 'mean', 'episode' or 'step': which ensemble member's prediction
      is the observation (see the module docstring); a single model steps
      itself ('mean').
    disagreement_penalty: reward -= this * disagreement (ensembles only).
    penalty_floor: the penalty charges only the disagreement above this
      (``disagreement_stats``' quantiles of the validation data give its
      scale); 0: all of it. Needs a penalty.
    reward_penalty: reward -= this * the std across members of their task
      rewards (ensembles only; the metric 'reward_spread' is that std).
    disagreement_threshold: end the episode where the disagreement exceeds
      this (ensembles only); None: never. ``disagreement_stats`` of the
      validation data gives its scale.
    halt_penalty: the reward of the step that ends an episode by the
      threshold is ``-halt_penalty`` (0: that unreliable step earns nothing).
    dataset_starts: the fraction, in [0, 1], of episodes that start from a
      state of ``dataset`` (drawn from all its S_t) instead of a real reset.
    fall_penalty: >= 0, subtracted from the reward of a step on which the
      predicted robot falls (by the model's fall rule, margin included);
      MJX's rewards are unchanged.
    fall_margin: (height, pitch) >= 0 by which the healthy ranges of the
      robot's fall rule narrow at both finite ends, in the model only (see
      the module docstring); (0, 0): the robot's rule.
    fall_head: a ``FallHead`` fit on this model (``fit_fall_head``): the
      episode also ends with its probability each step; None: only the
      fall rule on the predicted state ends it.
    reanchor_every: N >= 1: after every N-th step of an episode the hidden
      state restarts from the corrector's reading of the predicted
      observation (see the module docstring); 0: never (one open loop per
      episode).

  Raises:
    ValueError: unknown task, reset mode or member mode, an uncertainty
      option for a single model, a bad value, or a model/dataset of another
      robot or sensor layout.
  """

  def __init__(self, self_model, robot: str | envs_lib.RobotConfig,
               task: str = 'walk', reset: str = 'mjx', dataset=None,
               n_frames: int | None = None, *, member: str = 'mean',
               disagreement_penalty: float = 0.0,
               penalty_floor: float = 0.0,
               disagreement_threshold: float | None = None,
               halt_penalty: float = 0.0, dataset_starts: float = 0.0,
               fall_margin: Sequence[float] = (0.0, 0.0),
               fall_penalty: float = 0.0, reward_penalty: float = 0.0,
               fall_head=None, reanchor_every: int = 0):
    if reset not in RESETS:
      raise ValueError(f'reset must be one of {RESETS}, got {reset!r}')
    if member not in MEMBERS:
      raise ValueError(f'member must be one of {MEMBERS}, got {member!r}')
    self._ensemble = hasattr(self_model, 'predict_members')
    num_members = int(getattr(self_model, 'num_members', 1))
    asked = {k: v for k, v in (
        ('member', member if member != 'mean' else None),
        ('disagreement_penalty', disagreement_penalty or None),
        ('reward_penalty', reward_penalty or None),
        ('disagreement_threshold', disagreement_threshold)) if v is not None}
    if asked and num_members < 2:
      raise ValueError(
          f'{", ".join(f"{k}={v!r}" for k, v in asked.items())} needs an '
          f'ensemble of at least 2 members (an EnsembleModel; this model has '
          f'{num_members}): one model has no disagreement to act on')
    if not disagreement_penalty >= 0:
      raise ValueError('disagreement_penalty must be >= 0, got '
                       f'{disagreement_penalty}')
    if not reward_penalty >= 0:
      raise ValueError(f'reward_penalty must be >= 0, got {reward_penalty}')
    if not penalty_floor >= 0:
      raise ValueError(f'penalty_floor must be >= 0, got {penalty_floor}')
    if penalty_floor and not disagreement_penalty:
      raise ValueError(f'penalty_floor={penalty_floor!r} needs a '
                       'disagreement_penalty: alone it does nothing')
    if disagreement_threshold is not None and not disagreement_threshold > 0:
      raise ValueError('disagreement_threshold must be positive, got '
                       f'{disagreement_threshold}')
    if not halt_penalty >= 0:
      raise ValueError(f'halt_penalty must be >= 0, got {halt_penalty}')
    if not fall_penalty >= 0:
      raise ValueError(f'fall_penalty must be >= 0, got {fall_penalty}')
    if int(reanchor_every) != reanchor_every or reanchor_every < 0:
      raise ValueError('reanchor_every must be an integer >= 0 (0: never), '
                       f'got {reanchor_every!r}')
    if not 0.0 <= dataset_starts <= 1.0:
      raise ValueError(f'dataset_starts must be in [0, 1], got '
                       f'{dataset_starts}')
    # The model's sensor names say its velocity frame; the real env (reset
    # draws, dt, the task's rule) must measure in the same one.
    self._real = envs_lib.make(
        robot if isinstance(robot, str) else robot.name, task=task,
        n_frames=n_frames, velocity_frame=envs_lib.velocity_frame(
            self_model.config.sensor_names))
    self.robot = self._real.robot
    self.spec = self._real.spec
    self.fall_margin = check_fall_margin(fall_margin)
    # The task context the model's steps are scored with: the robot's, or
    # one whose fall rule is narrowed by the margin.
    self.ctx = dataclasses.replace(
        self._real.ctx, robot=narrowed_fall_rule(self.robot,
                                                 *self.fall_margin))
    self.task_name = task
    self._task = envs_lib.get_task(task)
    check_compatible(self_model, self.robot, self.spec,
                     self._real.action_size)
    self.self_model = self_model
    self.reset_mode = reset
    self.num_members = num_members
    self.member = member
    self.disagreement_penalty = float(disagreement_penalty)
    self.penalty_floor = float(penalty_floor)
    self.reward_penalty = float(reward_penalty)
    self.disagreement_threshold = (None if disagreement_threshold is None
                                   else float(disagreement_threshold))
    self.halt_penalty = float(halt_penalty)
    self.fall_penalty = float(fall_penalty)
    if fall_head is not None:
      fall_head.check(self_model)
    self.fall_head = fall_head
    self.reanchor_every = int(reanchor_every)
    self.dataset_starts = float(dataset_starts)
    self._starts = self._data_states = None
    if reset == 'dataset' or dataset_starts > 0:
      if dataset is None:
        raise ValueError(f"reset='dataset' and dataset_starts > 0 need a "
                         f'dataset (reset={reset!r}, dataset_starts='
                         f'{dataset_starts})')
      self.spec.require('the dataset', dataset.robot, dataset.sensor_names,
                        'collect it again')
    if reset == 'dataset':
      self._starts = jnp.asarray(initial_states(dataset))
    if dataset_starts > 0:
      self._data_states = jnp.asarray(
          np.asarray(dataset.obs, np.float32).reshape(-1, self.spec.size))
    # Randomness inside the env (a key in info) only where an option needs
    # it: a single model with the defaults keeps brax's state as it was.
    self._needs_key = ((self._ensemble and num_members > 1 and
                        member != 'mean') or dataset_starts > 0 or
                       fall_head is not None)
    z_index = self.spec.index('z')
    self._z = z_index
    self._vx = self.spec.index(self.spec.forward)
    lateral = self.spec.lateral
    self._vy = None if lateral is None else self.spec.index(lateral)

  # -- brax Env contract ------------------------------------------------------
  @property
  def observation_size(self) -> int:
    return self.spec.size

  @property
  def action_size(self) -> int:
    return self._real.action_size

  @property
  def backend(self) -> str:
    return 'model'

  @property
  def dt(self) -> float:
    return self._real.dt

  @property
  def episode_length(self) -> int:
    return self.robot.episode_length

  @property
  def real_env(self) -> envs_lib.RobotEnv:
    """The MJX env of the same robot and task (reset draws, evaluation)."""
    return self._real

  def sample_initial_state(self, rng: jax.Array) -> jax.Array:
    """[D] a real initial sensor state from the reset distribution."""
    if self._starts is None:
      return self._real.reset(rng).obs
    i = jax.random.randint(rng, (), 0, self._starts.shape[0])
    return self._starts[i]

  def _mix(self, rng: jax.Array, real: jax.Array) -> jax.Array:
    """[D] an episode's first state: with probability ``dataset_starts`` a
    state of the dataset, else ``real``."""
    if self._data_states is None:
      return real
    k_use, k_pick = jax.random.split(rng)
    i = jax.random.randint(k_pick, (), 0, self._data_states.shape[0])
    use = jax.random.uniform(k_use) < self.dataset_starts
    return jnp.where(use, self._data_states[i], real)

  def reset(self, rng: jax.Array) -> brax_base.State:
    if not self._needs_key:  # as ever: the rng draws the real start only
      return self.reset_from(self.sample_initial_state(rng))
    k_real, k_mix, k_env = jax.random.split(rng, 3)
    real = self.sample_initial_state(k_real)
    state = self.reset_from(self._mix(k_mix, real), k_env)
    if self._data_states is not None:
      # The slot's real start, for the restarts that are not dataset draws.
      state.info['model_real_start'] = real
    return state

  def _observed(self, obs: jax.Array):
    """The hidden state of an open loop starting at ``obs`` [D]: the
    corrector's reading of it from the initial state."""
    return self.self_model.observe(self.self_model.init_hidden(()), obs)

  def _fresh(self, obs: jax.Array) -> ModelPipelineState:
    hidden = self._observed(obs)
    position = jnp.stack([jnp.zeros(()), jnp.zeros(()), obs[self._z]])
    zero = jnp.zeros((), jnp.int32)
    return ModelPipelineState(hidden=hidden, position=position, member=zero,
                              steps=zero)

  def reset_from(self, obs: jax.Array, rng: jax.Array | None = None
                 ) -> brax_base.State:
    """Starts an episode from a given real sensor state [D].

    Args:
      obs: [D] the first state, raw units.
      rng: key of the env's own draws (members, restarts), where an option
        needs them; default a fixed key. Ignored otherwise.
    """
    obs = jnp.asarray(obs, jnp.float32)
    ps = self._fresh(obs)
    zero = jnp.zeros((), jnp.float32)
    info = {}
    if self._needs_key:
      info['model_key'] = rng if rng is not None else jax.random.PRNGKey(0)
    if self._data_states is not None:
      info['model_real_start'] = obs
    return brax_base.State(pipeline_state=ps, obs=obs, reward=zero, done=zero,
                           metrics=self._metrics(ps.position, zero, zero),
                           info=info)

  def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
    """Predicts the next sensor state for an action in [-1, 1]."""
    action = jnp.clip(action, -1.0, 1.0)
    ps = state.pipeline_state
    info = state.info
    if self._needs_key:
      key, k_member, k_restart = jax.random.split(info['model_key'], 3)
      info = dict(info, model_key=key)
    member, disagreement = ps.member, None
    if self._ensemble:
      hidden, members = self.self_model.predict_members(ps.hidden, action)
      members = jnp.asarray(members, jnp.float32)  # [K, D]
      # Any member diverging ends the episode: the ensemble is lost there.
      finite = jnp.all(jnp.isfinite(members))
      disagreement = jnp.where(finite, ensemble_lib.disagreement(
          self.self_model.normalizer.normalize(members)), 0.0)
      if self.member == 'mean':
        pred = jnp.mean(members, axis=0)
      else:
        draw = jax.random.randint(k_member, (), 0, self.num_members)
        member = draw if self.member == 'step' else jnp.where(
            ps.steps == 0, draw, ps.member)
        pred = members[member]
    else:
      hidden, pred = self.self_model.predict(ps.hidden, action)
      pred = jnp.asarray(pred, jnp.float32)
      finite = jnp.all(jnp.isfinite(pred))
    # A diverging model must not poison PPO with NaNs: end the episode there
    # and keep the last finite state.
    pred = jnp.where(finite, pred, state.obs)
    task_reward, done = envs_lib.reward_and_done(self._task, self.ctx,
                                                 state.obs, action, pred)
    task_reward = jnp.where(finite, task_reward, 0.0)
    # A fall by the rule: a diverging model's end is not the robot's.
    fell = jnp.logical_and(finite, envs_lib.fallen(self.ctx, pred))
    fall_prob = None
    if self.fall_head is not None:
      # Its own stream, derived from the member draw's key, so that the
      # other options' draws stay what they were without a head.
      fall_prob = jnp.where(finite, self.fall_head.prob(hidden), 0.0)
      drawn = jax.random.uniform(jax.random.fold_in(k_member, 0xFA11)
                                 ) < fall_prob
      fell = jnp.logical_or(fell, drawn)
      done = jnp.maximum(done, drawn.astype(done.dtype))
    done = jnp.where(finite, done, 1.0)
    reward = task_reward
    if self.fall_penalty:
      reward = reward - self.fall_penalty * fell.astype(jnp.float32)
    if self.disagreement_penalty:
      reward = reward - self.disagreement_penalty * disagreement_excess(
          disagreement, self.penalty_floor)
    spread = None
    if self.reward_penalty:
      # Each member's own reward for this step, from the same previous
      # observation and action: their spread is the reward's uncertainty.
      rewards = jax.vmap(lambda m: envs_lib.reward_and_done(
          self._task, self.ctx, state.obs, action, m)[0])(members)
      spread = jnp.where(finite, jnp.std(rewards), 0.0)
      reward = reward - self.reward_penalty * spread
    halted = None
    if self.disagreement_threshold is not None:
      halted = disagreement > self.disagreement_threshold
      reward = jnp.where(halted, -self.halt_penalty, reward)
      done = jnp.where(halted, 1.0, done)
    if self.reanchor_every:
      # After the head read the hidden state that made this prediction: the
      # next open loop starts from the prediction, as an episode starts
      # from a real state.
      anchor = (ps.steps + 1) % self.reanchor_every == 0
      hidden = jax.tree_util.tree_map(
          lambda f, h: jnp.where(anchor, f, h), self._observed(pred), hidden)
    vy = pred[self._vy] if self._vy is not None else jnp.zeros(())
    position = jnp.stack([ps.position[0] + self.dt * pred[self._vx],
                          ps.position[1] + self.dt * vy, pred[self._z]])
    ps = ModelPipelineState(hidden=hidden, position=position, member=member,
                            steps=ps.steps + 1)
    if self._data_states is not None and 'first_obs' in info:
      # Under brax's AutoResetWrapper: a fresh restart target every step
      # (mixed afresh from the slot's real start, or from a new draw of the
      # data's real starts), so each episode's start is drawn anew.
      k_real, k_mix = jax.random.split(k_restart)
      real = (self.sample_initial_state(k_real) if self._starts is not None
              else info['model_real_start'])
      restart = self._mix(k_mix, real)
      info = dict(info, first_obs=restart,
                  first_pipeline_state=self._fresh(restart))
    # Keep keys that wrappers added (brax's EvalWrapper adds 'reward'):
    # scan carries need one pytree structure.
    metrics = dict(state.metrics,
                   **self._metrics(position, task_reward, disagreement,
                                   halted, spread, fall_prob))
    return state.replace(pipeline_state=ps, obs=pred, reward=reward, done=done,
                         metrics=metrics, info=info)

  def _metrics(self, position, task_reward, disagreement=None, halted=None,
               spread=None, fall_prob=None):
    # The real env's keys, so model and MJX training report alike; an
    # ensemble adds its disagreement (and, with a threshold, the halts).
    out = {'x_position': position[0], 'y_position': position[1],
           'z_position': position[2], 'task_reward': task_reward}
    if self._ensemble:
      out['disagreement'] = (jnp.zeros((), jnp.float32) if disagreement is
                             None else disagreement)
    if self.reward_penalty:
      out['reward_spread'] = (jnp.zeros((), jnp.float32) if spread is None
                              else spread)
    if self.fall_head is not None:
      out['fall_prob'] = (jnp.zeros((), jnp.float32) if fall_prob is None
                          else fall_prob)
    if self.disagreement_threshold is not None:
      out['halted'] = (jnp.zeros((), jnp.float32) if halted is None else
                       halted.astype(jnp.float32))
    return out
