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

A free-floating robot may measure its horizontal velocity in its heading's
frame instead (``RobotConfig.velocity_frame='heading'``), as the paper's
PyBullet robots do: ``vel_fwd`` along the direction the base faces (its yaw)
and ``vel_side`` to its left take the places of ``vel_x`` and ``vel_y``, and
the walk rewards ``vel_fwd``. Why it matters: the state has no heading, so a
world-frame velocity's change is not a function of the state (the same leg
push sends the body along x or along y), while a heading-frame one is (the
physics does not depend on the yaw). The names differ so that data and
models of one frame cannot be used as the other's; :func:`velocity_frame`
reads the frame back from the names.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np


BASE_FREE = ('vel_x', 'vel_y', 'vel_z', 'roll', 'pitch', 'z')
BASE_FREE_HEADING = ('vel_fwd', 'vel_side', 'vel_z', 'roll', 'pitch', 'z')
BASE_PLANAR = ('vel_x', 'vel_z', 'pitch', 'z')
VELOCITY_FRAMES = ('world', 'heading')


def velocity_frame(names: Sequence[str]) -> str:
  """'heading' if sensor ``names`` measure velocity in the heading's frame
  (they hold ``vel_fwd``), else 'world'."""
  return 'heading' if 'vel_fwd' in names else 'world'


def forward_velocity(names: Sequence[str]) -> str:
  """The name of the forward velocity among sensor ``names``: ``vel_fwd``
  (along the heading) or ``vel_x`` (world x)."""
  return 'vel_fwd' if velocity_frame(names) == 'heading' else 'vel_x'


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
  def velocity_frame(self) -> str:
    """'world' or 'heading': the frame of the horizontal velocities."""
    return velocity_frame(self.names)

  @property
  def forward(self) -> str:
    """The name of the forward velocity: ``vel_x`` (world x) or ``vel_fwd``
    (along the heading)."""
    return forward_velocity(self.names)

  @property
  def lateral(self) -> str | None:
    """The horizontal velocity across ``forward`` (None for planar robots)."""
    name = 'vel_side' if self.velocity_frame == 'heading' else 'vel_y'
    return name if name in self.names else None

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
  velocity_frame: str = 'world'  # 'world' or 'heading' (free base only)


def check_velocity_frame(frame: str, planar: bool, robot: str = '') -> str:
  """``frame`` if valid for the robot, else a ValueError saying why."""
  if frame not in VELOCITY_FRAMES:
    raise ValueError(f'velocity_frame must be one of {VELOCITY_FRAMES}, got '
                     f'{frame!r}')
  if planar and frame != 'world':
    raise ValueError(f'{robot or "a planar robot"} moves in the x-z plane: '
                     'its heading never turns, so its only velocity frame is '
                     "'world'")
  return frame


def make_layout(robot: str, planar: bool, mj_model,
                velocity_frame: str = 'world') -> SensorLayout:
  """Builds the sensor layout of a compiled MuJoCo model.

  Args:
    robot: the robot's name.
    planar: whether its base moves in the x-z plane only.
    mj_model: its ``mujoco.MjModel``.
    velocity_frame: 'world', or 'heading' for a free base (see the module's
      docstring).

  Returns:
    The layout, with the spec naming each dimension.
  """
  import mujoco  # local: only needed when a model is built

  check_velocity_frame(velocity_frame, planar, robot)

  root_dofs = 3 if planar else 6
  root_qpos = 3 if planar else 7
  joint_ids = [j for j in range(mj_model.njnt)
               if mj_model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
               and mj_model.jnt_qposadr[j] >= root_qpos]
  names = [mj_model.joint(j).name for j in joint_ids]
  qpos_adr = np.array([mj_model.jnt_qposadr[j] for j in joint_ids])
  qvel_adr = np.array([mj_model.jnt_dofadr[j] for j in joint_ids])
  assert qpos_adr.min() >= root_qpos and qvel_adr.min() >= root_dofs
  base = (BASE_PLANAR if planar else
          BASE_FREE_HEADING if velocity_frame == 'heading' else BASE_FREE)
  spec = SensorSpec(
      robot=robot,
      names=tuple([f'qpos:{n}' for n in names] + [f'qvel:{n}' for n in names]
                  + list(base)))
  root_body = int(mj_model.jnt_bodyid[0])
  return SensorLayout(spec=spec, planar=planar, joint_qpos=qpos_adr,
                      joint_qvel=qvel_adr,
                      base_z0=float(mj_model.body_pos[root_body][2]),
                      velocity_frame=velocity_frame)


def roll_pitch(quat: jax.Array) -> tuple[jax.Array, jax.Array]:
  """Roll and pitch (rad) of a unit quaternion ``[w, x, y, z]``."""
  w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
  roll = jnp.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
  pitch = jnp.arcsin(jnp.clip(2 * (w * y - z * x), -1.0, 1.0))
  return roll, pitch


def yaw(quat: jax.Array) -> jax.Array:
  """Heading (rad, about world z) of a unit quaternion ``[w, x, y, z]``, in
  the z-y-x convention of :func:`roll_pitch`."""
  w, x, y, z = quat[..., 0], quat[..., 1], quat[..., 2], quat[..., 3]
  return jnp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def to_heading_frame(quat: jax.Array, vx: jax.Array, vy: jax.Array
                     ) -> tuple[jax.Array, jax.Array]:
  """World-frame horizontal velocity -> (forward, leftward) along the heading
  of ``quat`` (PyBullet's locomotors' ``vx, vy``)."""
  heading = yaw(quat)
  c, s = jnp.cos(heading), jnp.sin(heading)
  return c * vx + s * vy, -s * vx + c * vy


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
    # A free joint's qvel[:3] is the base's linear velocity in world axes.
    vx, vy = qvel[0], qvel[1]
    if layout.velocity_frame == 'heading':
      vx, vy = to_heading_frame(qpos[3:7], vx, vy)
    base = jnp.stack([vx, vy, qvel[2], roll, pitch, qpos[2]])
  return jnp.concatenate(joints + [base])


def columns(spec: SensorSpec, names: Sequence[str]) -> list[int]:
  """Indices of several named dimensions."""
  return [spec.index(n) for n in names]
