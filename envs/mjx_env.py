"""The real robot: a brax ``Env`` simulated by MuJoCo MJX.

The env is pure: ``reset(rng)`` and ``step(state, action)`` are jittable and
vmappable, and batching lives in brax's wrappers (or in ``jax.vmap``), never
in here. ``pipeline_state`` is MJX's ``Data``; ``obs`` is the sensor state;
``reward`` and ``done`` come from the task function.
"""

from __future__ import annotations

import functools
import os

import jax
import jax.numpy as jnp
import mujoco
from brax.envs import base as brax_base
from brax.io import mjcf as brax_mjcf
from mujoco import mjx

from zsl_jax.envs import robots as robots_lib
from zsl_jax.envs import sensors
from zsl_jax.envs import tasks as tasks_lib

ASSETS = os.path.join(os.path.dirname(__file__), 'assets')


def load_model(robot: robots_lib.RobotConfig):
  """Compiles a robot's MJCF once; returns (MjModel, mjx.Model, layout)."""
  # Keyed on what shapes the model only, so configs that differ in episode
  # length or fall ranges share one device model.
  return _load_model(robot.name, robot.xml, robot.planar, robot.mjx_options,
                     robot.velocity_frame)


@functools.lru_cache(maxsize=None)
def _load_model(name, xml, planar, mjx_options, velocity_frame='world'):
  # brax's loader fuses bodies joined without a joint (ant: 14 -> 10 bodies),
  # which MJX steps faster; the joints, and so the sensor state, are the same.
  mj_model = brax_mjcf.load_mjmodel(os.path.join(ASSETS, xml))
  for field, value in mjx_options:
    setattr(mj_model.opt, field, value)
  layout = sensors.make_layout(name, planar, mj_model, velocity_frame)
  return mj_model, mjx.put_model(mj_model), layout


class RobotEnv(brax_base.Env):
  """One MJX robot with the sensor-state observation and a task's reward.

  Args:
    robot: a robot name from ``ROBOTS`` or a :class:`RobotConfig`.
    task: a task name from ``TASKS``.
    n_frames: physics steps per control step (default: the robot's).
    episode_length: control steps per episode (default: the robot's); read by
      data collection and PPO, which end episodes, not by ``step``.
    velocity_frame: 'world' or 'heading' (default: the robot's, 'world'):
      the frame of the base's horizontal velocity sensors (free base only).
  """

  def __init__(self, robot: str | robots_lib.RobotConfig, task: str = 'walk',
               n_frames: int | None = None, episode_length: int | None = None,
               velocity_frame: str | None = None):
    if isinstance(robot, str):
      robot = robots_lib.get_robot(robot)
    if velocity_frame is not None:
      robot = robot.replace(velocity_frame=velocity_frame)
    for name, value in (('n_frames', n_frames),
                        ('episode_length', episode_length)):
      if value is not None:
        if int(value) < 1:
          raise ValueError(f'{name} must be positive, got {value}')
        robot = robot.replace(**{name: int(value)})
    self.robot = robot
    self.task_name = task
    self._task = tasks_lib.get_task(task)
    self.mj_model, self.sys, self.layout = load_model(robot)
    self.spec = self.layout.spec
    self.ctx = tasks_lib.TaskContext(robot=robot, spec=self.spec)
    lo, hi = self.mj_model.actuator_ctrlrange.T
    self._ctrl_mid = jnp.asarray((hi + lo) / 2, jnp.float32)
    self._ctrl_half = jnp.asarray((hi - lo) / 2, jnp.float32)
    self._init_q = jnp.asarray(self.mj_model.qpos0, jnp.float32)

  # -- brax Env contract ----------------------------------------------------
  @property
  def observation_size(self) -> int:
    return self.spec.size

  @property
  def action_size(self) -> int:
    return int(self.mj_model.nu)

  @property
  def backend(self) -> str:
    return 'mjx'

  @property
  def dt(self) -> float:
    """Seconds of simulated time per control step."""
    return float(self.mj_model.opt.timestep) * self.robot.n_frames

  @property
  def episode_length(self) -> int:
    return self.robot.episode_length

  def reset(self, rng: jax.Array) -> brax_base.State:
    """Draws an initial state: the standing pose plus the robot's noise."""
    rng_q, rng_v = jax.random.split(rng)
    noise = self.robot.reset_noise
    qpos = self._init_q + jax.random.uniform(
        rng_q, (self.mj_model.nq,), minval=-noise, maxval=noise)
    if self.robot.reset_velocity_noise == 'normal':
      qvel = noise * jax.random.normal(rng_v, (self.mj_model.nv,))
    else:
      qvel = jax.random.uniform(rng_v, (self.mj_model.nv,), minval=-noise,
                                maxval=noise)
    data = mjx.make_data(self.sys).replace(qpos=qpos, qvel=qvel)
    data = mjx.forward(self.sys, data)
    obs = self.observe(data)
    zero = jnp.zeros((), jnp.float32)
    return brax_base.State(pipeline_state=data, obs=obs, reward=zero,
                           done=zero, metrics=self._metrics(data, zero))

  def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
    """Applies an action in [-1, 1] for ``n_frames`` physics steps."""
    action = jnp.clip(action, -1.0, 1.0)
    ctrl = self._ctrl_mid + self._ctrl_half * action
    data = state.pipeline_state.replace(ctrl=ctrl)
    data = jax.lax.fori_loop(0, self.robot.n_frames,
                             lambda _, d: mjx.step(self.sys, d), data)
    obs = self.observe(data)
    reward, done = tasks_lib.reward_and_done(self._task, self.ctx, state.obs,
                                             action, obs)
    # Keys that wrappers put in the metrics (brax's EvalWrapper adds
    # 'reward') are kept, so a scan over steps sees one carry structure.
    metrics = dict(state.metrics, **self._metrics(data, reward))
    return state.replace(pipeline_state=data, obs=obs, reward=reward,
                         done=done, metrics=metrics)

  # -- helpers ----------------------------------------------------------------
  def observe(self, data: mjx.Data) -> jax.Array:
    """[D] sensor state of an MJX ``Data``."""
    return sensors.sensor_state(self.layout, data.qpos, data.qvel)

  def base_position(self, data: mjx.Data) -> jax.Array:
    """[3] world position of the base (x, y, z)."""
    if self.robot.planar:
      return jnp.stack([data.qpos[0], jnp.zeros_like(data.qpos[0]),
                        self.layout.base_z0 + data.qpos[1]])
    return data.qpos[:3]

  def _metrics(self, data, reward):
    # The same keys at reset and step, so brax's wrappers and the first step
    # after a reset see one pytree structure (no recompiles).
    pos = self.base_position(data)
    return {'x_position': pos[0], 'y_position': pos[1], 'z_position': pos[2],
            'task_reward': reward}
