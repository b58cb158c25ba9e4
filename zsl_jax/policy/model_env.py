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

Example::

  model = SelfModel.load('runs/ant/model')
  env = ModelEnv(model, 'ant', task='jump')
  state = jax.jit(env.reset)(jax.random.PRNGKey(0))
  state = jax.jit(env.step)(state, jnp.zeros(env.action_size))
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
from brax.envs import base as brax_base
from flax import struct

from zsl_jax import envs as envs_lib

RESETS = ('mjx', 'dataset')


@struct.dataclass
class ModelPipelineState:
  """What the model env carries between steps (brax's ``pipeline_state``).

  Attributes:
    hidden: the self-model's opaque hidden state pytree.
    position: [3] dead-reckoned base position (x, y from the predicted
      velocities times dt, z as predicted): the model has no absolute x-y
      sensor, and this gives the same ``x_position`` metric as the real env.
  """

  hidden: Any
  position: jax.Array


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

  Raises:
    ValueError: unknown task or reset mode, or a model/dataset of another
      robot or sensor layout.
  """

  def __init__(self, self_model, robot: str | envs_lib.RobotConfig,
               task: str = 'walk', reset: str = 'mjx', dataset=None,
               n_frames: int | None = None):
    if reset not in RESETS:
      raise ValueError(f'reset must be one of {RESETS}, got {reset!r}')
    self._real = envs_lib.make(robot if isinstance(robot, str) else robot.name,
                               task=task, n_frames=n_frames)
    self.robot = self._real.robot
    self.spec = self._real.spec
    self.ctx = self._real.ctx
    self.task_name = task
    self._task = envs_lib.get_task(task)
    check_compatible(self_model, self.robot, self.spec,
                     self._real.action_size)
    self.self_model = self_model
    self.reset_mode = reset
    self._starts = None
    if reset == 'dataset':
      if dataset is None:
        raise ValueError("reset='dataset' needs a dataset")
      self.spec.require('the dataset', dataset.robot, dataset.sensor_names,
                        'collect it again')
      self._starts = jnp.asarray(initial_states(dataset))
    z_index = self.spec.index('z')
    self._z = z_index
    self._vx = self.spec.index('vel_x')
    self._vy = self.spec.index('vel_y') if self.spec.has('vel_y') else None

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

  def reset(self, rng: jax.Array) -> brax_base.State:
    return self.reset_from(self.sample_initial_state(rng))

  def reset_from(self, obs: jax.Array) -> brax_base.State:
    """Starts an episode from a given real sensor state [D]."""
    obs = jnp.asarray(obs, jnp.float32)
    hidden = self.self_model.observe(self.self_model.init_hidden(()), obs)
    position = jnp.stack([jnp.zeros(()), jnp.zeros(()), obs[self._z]])
    zero = jnp.zeros((), jnp.float32)
    ps = ModelPipelineState(hidden=hidden, position=position)
    return brax_base.State(pipeline_state=ps, obs=obs, reward=zero, done=zero,
                           metrics=self._metrics(position, zero))

  def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
    """Predicts the next sensor state for an action in [-1, 1]."""
    action = jnp.clip(action, -1.0, 1.0)
    ps = state.pipeline_state
    hidden, pred = self.self_model.predict(ps.hidden, action)
    pred = jnp.asarray(pred, jnp.float32)
    # A diverging model must not poison PPO with NaNs: end the episode there
    # and keep the last finite state.
    finite = jnp.all(jnp.isfinite(pred))
    pred = jnp.where(finite, pred, state.obs)
    reward, done = envs_lib.reward_and_done(self._task, self.ctx, state.obs,
                                            action, pred)
    reward = jnp.where(finite, reward, 0.0)
    done = jnp.where(finite, done, 1.0)
    vy = pred[self._vy] if self._vy is not None else jnp.zeros(())
    position = jnp.stack([ps.position[0] + self.dt * pred[self._vx],
                          ps.position[1] + self.dt * vy, pred[self._z]])
    ps = ModelPipelineState(hidden=hidden, position=position)
    # Keep keys that wrappers added (brax's EvalWrapper adds 'reward'):
    # scan carries need one pytree structure.
    metrics = dict(state.metrics, **self._metrics(position, reward))
    return state.replace(pipeline_state=ps, obs=pred, reward=reward, done=done,
                         metrics=metrics)

  def _metrics(self, position, reward):
    # The real env's keys, so model and MJX training report alike.
    return {'x_position': position[0], 'y_position': position[1],
            'z_position': position[2], 'task_reward': reward}
