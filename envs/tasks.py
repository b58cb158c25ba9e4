"""Tasks: pure JAX functions of (state, action, next state).

A task gives a reward and whether it ends the episode. The same function
scores the real MJX env and the self-model env, so a policy trained in the
model is judged by exactly the rule it learned under. Falls (leaving the
robot's healthy height or pitch range) end an episode under every task; they
are added by :func:`reward_and_done`, not by each task.

Adding a task needs nothing else::

  def stand_tall(ctx, state, action, next_state):
    z = next_state[ctx.spec.index('z')]
    return z - ctx.robot.standing_height, jnp.zeros((), bool)

  zsl_jax.envs.register_task('stand_tall', stand_tall)
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp

from zsl_jax.envs.robots import RobotConfig
from zsl_jax.envs.sensors import SensorSpec


@dataclasses.dataclass(frozen=True)
class TaskContext:
  """What a task may read besides the states: the robot and its sensor names."""

  robot: RobotConfig
  spec: SensorSpec


# (ctx, state [D], action [A], next_state [D]) -> (reward [], done [] bool)
TaskFn = Callable[[TaskContext, jax.Array, jax.Array, jax.Array],
                  tuple[jax.Array, jax.Array]]

TASKS: dict[str, TaskFn] = {}


def register_task(name: str, fn: TaskFn, *, overwrite: bool = False) -> TaskFn:
  """Registers a task under ``name`` so ``make(robot, task=name)`` finds it."""
  if not callable(fn):
    raise TypeError(f'task {name!r} must be a callable, got {type(fn)}')
  if name in TASKS and not overwrite and TASKS[name] is not fn:
    raise ValueError(f'task {name!r} is already registered; pass overwrite=True')
  TASKS[name] = fn
  return fn


def get_task(name: str) -> TaskFn:
  try:
    return TASKS[name]
  except KeyError:
    raise ValueError(
        f'unknown task {name!r}; valid tasks: {", ".join(TASKS)}') from None


def walk(ctx: TaskContext, state, action, next_state):
  """Reward = forward velocity: a return is the distance travelled / dt.

  Forward is world x (``vel_x``), or, for a robot measuring its velocity in
  its heading's frame, the direction it faces (``vel_fwd``, the paper's).
  """
  del state, action
  return next_state[ctx.spec.index(ctx.spec.forward)], jnp.zeros((), bool)


def jump(ctx: TaskContext, state, action, next_state):
  """Reward = upward (z) velocity; the episode ends once the base is high.

  As in the paper, passing a height threshold (``jump_height`` above the
  standing height) ends the episode, which keeps the learning smooth.
  """
  del state, action
  reward = next_state[ctx.spec.index('vel_z')]
  high = ctx.robot.standing_height + ctx.robot.jump_height
  return reward, next_state[ctx.spec.index('z')] > high


register_task('walk', walk)
register_task('jump', jump)


def fallen(ctx: TaskContext, next_state: jax.Array) -> jax.Array:
  """True where the base left the robot's healthy height or pitch range."""
  z = next_state[ctx.spec.index('z')]
  pitch = next_state[ctx.spec.index('pitch')]
  (z_lo, z_hi), (p_lo, p_hi) = ctx.robot.healthy_z, ctx.robot.healthy_pitch
  healthy = (z > z_lo) & (z < z_hi) & (pitch > p_lo) & (pitch < p_hi)
  return ~healthy


def reward_and_done(task: TaskFn, ctx: TaskContext, state, action, next_state):
  """A task's reward, and done where it ends the episode or the robot fell.

  Args:
    task: the task function.
    ctx: robot and sensor spec.
    state: [D] sensor state before the action.
    action: [A] action in [-1, 1].
    next_state: [D] sensor state after it.

  Returns:
    (reward [] float32, done [] float32), done as brax expects it.
  """
  reward, task_done = task(ctx, state, action, next_state)
  done = jnp.logical_or(task_done, fallen(ctx, next_state))
  return jnp.asarray(reward, jnp.float32), done.astype(jnp.float32)
