"""The sensor state: what the robot measures, with no task information.

Layout, in this order (the paper's sensor state plus the base height):

========================  =====================================================
``qpos:<joint>``          position of each actuated joint (rad), XML order
``qvel:<joint>``          velocity of each actuated joint (rad/s), same order
``vel_x``                 base linear velocity along world x (m/s)
``vel_y``                 base linear velocity along world y (free base only)
``vel_z``                 base linear velocity along world z (m/s)
``roll``                  base roll (rad, free base only)
``pitch``                 base pitch (rad)
``z``                     base height above the floor (m)
========================  =====================================================

Planar robots (hopper, halfcheetah, walker2d) move in the x-z plane: their
y velocity and roll are zero by construction, so they are left out rather
than fed to the self-model as constant columns. Velocities are in the world
frame, the frame the walk and jump rewards are defined in.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np


BASE_FREE = ('vel_x', 'vel_y', 'vel_z', 'roll', 'pitch', 'z')
BASE_PLANAR = ('vel_x', 'vel_z', 'pitch', 'z')


@dataclasses.dataclass(frozen=True)
class SensorSpec:
  """Names every dimension of a robot's sensor state.

  Attributes:
    robot: robot name.
    names: one name per dimension, in order.
  """

  robot: str
  names: tuple[str, ...]

  @property
  def size(self) -> int:
    return len(self.names)

  def index(self, name: str) -> int:
    """Position of a named dimension (a static int, safe under jit)."""
    try:
      return self.names.index(name)
    except ValueError:
      raise KeyError(
          f'{self.robot} has no sensor {name!r}; it has {self.names}') from None

  def has(self, name: str) -> bool:
    return name in self.names

  @property
  def joint_names(self) -> tuple[str, ...]:
    return tuple(n[len('qpos:'):] for n in self.names if n.startswith('qpos:'))

  def require(self, what: str, robot: str, names, remedy: str) -> None:
    """Raises a clear ValueError unless something built for ``robot`` and
    reading sensors ``names`` (a dataset, a self-model, a policy) fits.

    Args:
      what: what is checked, for the message ("the policy").
      robot: the robot it was made for.
      names: the sensor names it reads.
      remedy: what the user should do, for the message.
    """
    if robot != self.robot:
      raise ValueError(f'{what} is of robot {robot!r}, not {self.robot!r}')
    if tuple(names) != self.names:
      raise ValueError(f'{what} reads sensors {list(names)}, but '
                       f'{self.robot} has {list(self.names)}; {remedy}')

  def to_json(self) -> dict:
    return {'robot': self.robot, 'names': list(self.names)}

  @classmethod
  def from_json(cls, d: dict) -> 'SensorSpec':
    return cls(robot=str(d['robot']), names=tuple(str(n) for n in d['names']))


@dataclasses.dataclass(frozen=True)
class SensorLayout:
  """Where each sensor comes from in MuJoCo's qpos/qvel (static indices)."""

  spec: SensorSpec
  planar: bool
  joint_qpos: np.ndarray  # [J] qpos addresses of the actuated joints
  joint_qvel: np.ndarray  # [J] qvel addresses of the actuated joints
  base_z0: float  # height of the root body when its slide z joint is at 0


def make_layout(robot: str, planar: bool, mj_model) -> SensorLayout:
  """Builds the sensor layout of a compiled MuJoCo model.

  Args:
    robot: the robot's name.
    planar: whether its base moves in the x-z plane only.
    mj_model: its ``mujoco.MjModel``.

  Returns:
    The layout, with the spec naming each dimension.
  """
  import mujoco  # local: only needed when a model is built

  root_dofs = 3 if planar else 6
  root_qpos = 3 if planar else 7
  joint_ids = [j for j in range(mj_model.njnt)
               if mj_model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
               and mj_model.jnt_qposadr[j] >= root_qpos]
  names = [mj_model.joint(j).name for j in joint_ids]
  qpos_adr = np.array([mj_model.jnt_qposadr[j] for j in joint_ids])
  qvel_adr = np.array([mj_model.jnt_dofadr[j] for j in joint_ids])
  assert qpos_adr.min() >= root_qpos and qvel_adr.min() >= root_dofs
  base = BASE_PLANAR if planar else BASE_FREE
  spec = SensorSpec(
      robot=robot,
      names=tuple([f'qpos:{n}' for n in names] + [f'qvel:{n}' for n in names]
                  + list(base)))
  root_body = int(mj_model.jnt_bodyid[0])
  return SensorLayout(spec=spec, planar=planar, joint_qpos=qpos_adr,
                      joint_qvel=qvel_adr,
                      base_z0=float(mj_model.body_pos[root_body][2]))


def roll_pitch(quat: jax.Array) -> tuple[jax.Array, jax.Array]:
  """Roll and pitch (rad) of a unit quaternion ``[w, x, y, z]``."""
  w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
  roll = jnp.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
  pitch = jnp.arcsin(jnp.clip(2 * (w * y - z * x), -1.0, 1.0))
  return roll, pitch


def sensor_state(layout: SensorLayout, qpos: jax.Array,
                 qvel: jax.Array) -> jax.Array:
  """Reads the sensor state from generalised positions and velocities.

  It reads ``qpos``/``qvel`` rather than body poses, which MuJoCo computes
  before integrating and so lag one physics step behind after ``mj_step``.

  Args:
    layout: the robot's layout.
    qpos: [nq] generalised positions.
    qvel: [nv] generalised velocities.

  Returns:
    [D] sensor state, ordered as ``layout.spec.names``.
  """
  joints = [qpos[layout.joint_qpos], qvel[layout.joint_qvel]]
  if layout.planar:
    # Root joints in XML order: rootx (slide), rootz (slide), rooty (hinge).
    base = jnp.stack([qvel[0], qvel[1], qpos[2], layout.base_z0 + qpos[1]])
  else:
    roll, pitch = roll_pitch(qpos[3:7])
    base = jnp.stack([qvel[0], qvel[1], qvel[2], roll, pitch, qpos[2]])
  return jnp.concatenate(joints + [base])


def columns(spec: SensorSpec, names: Sequence[str]) -> list[int]:
  """Indices of several named dimensions."""
  return [spec.index(n) for n in names]
