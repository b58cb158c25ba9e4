"""The real robots: MJX hopper, halfcheetah, walker2d, ant and humanoid.

Installed as ``zsl_jax.envs`` (the top-level name ``envs`` belongs to another
PyPI distribution)::

  from zsl_jax import envs
  env = envs.make('ant', task='walk')      # a brax Env, pure reset/step
  spec = envs.sensor_spec('ant')           # names every observation column
  env = envs.make('ant', velocity_frame='heading')   # vel_fwd, vel_side
"""

import contextlib as _contextlib
import io as _io

# MJX prints "Failed to import warp" to stdout on import when its optional
# Warp backend is absent (we use the JAX one); keep the CLI's output ours.
with _contextlib.redirect_stdout(_io.StringIO()):
  from mujoco import mjx as _mjx  # noqa: F401

from zsl_jax.envs.mjx_env import RobotEnv, load_model
from zsl_jax.envs.robots import ROBOTS, RobotConfig, get_robot
from zsl_jax.envs.sensors import (VELOCITY_FRAMES, SensorSpec, forward_velocity,
                                   velocity_frame)
from zsl_jax.envs.tasks import (TASKS, TaskContext, fallen, get_task,
                                register_task, reward_and_done)


def make(robot: str, task: str = 'walk', **kwargs) -> RobotEnv:
  """Builds a robot's real env for a task.

  Args:
    robot: one of ``ROBOTS``.
    task: one of ``TASKS``.
    **kwargs: passed to :class:`RobotEnv` (e.g. ``n_frames``).

  Returns:
    A brax ``Env`` whose observation is the sensor state.
  """
  return RobotEnv(robot, task=task, **kwargs)


def sensor_spec(robot: str, velocity_frame: str = 'world') -> SensorSpec:
  """The names of every dimension of ``robot``'s sensor state (its
  horizontal velocities in ``velocity_frame``: 'world' or 'heading')."""
  return load_model(get_robot(robot).replace(
      velocity_frame=velocity_frame))[2].spec


__all__ = ['ROBOTS', 'TASKS', 'VELOCITY_FRAMES', 'RobotConfig', 'RobotEnv', 'SensorSpec',
           'TaskContext', 'fallen', 'forward_velocity', 'get_robot', 'get_task',
           'make', 'register_task', 'reward_and_done', 'sensor_spec',
           'velocity_frame']
