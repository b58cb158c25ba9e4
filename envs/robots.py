"""Per-robot configuration: which MJCF model, control rate, falls, resets.

The models in ``assets/`` are brax 0.14.2's MJCF files (Apache-2.0), copied so
that this package owns what it simulates. The physics options follow brax's
MJX envs (Newton solver, one iteration and four line-search steps for ant and
humanoid), so that throughput is compared like for like.

Defaults, and why:

* ``n_frames`` (physics steps per control step) is brax's, so the control
  periods are brax's too: hopper and walker2d 8 ms, halfcheetah and ant 50 ms,
  humanoid 15 ms.
* ``episode_length`` covers a few seconds of motion, enough for several gait
  cycles, while staying within a few multiples of the self-model's training
  horizon (the paper trains on 100-step sequences): a self-model predicts
  open-loop for a whole episode, and its error grows with the horizon. Hopper
  and walker2d: 400 steps (3.2 s); halfcheetah and ant: 200 steps (10 s);
  humanoid: 300 steps (4.5 s).
* ``healthy_z`` is the healthy height range of the base; leaving it ends an
  episode (a fall). Hopper and walker2d also fall when the torso pitches beyond
  ``healthy_pitch``. The ranges are brax's, except hopper's, which is the
  paper's PyBullet rule (see below).
* ``jump_height`` is how far above the standing height the base must rise for
  the jump task to end the episode (the paper ends the jump episode when the
  robot passes a defined z position).
"""

from __future__ import annotations

import dataclasses
import math

from zsl_jax.envs import sensors

INF = math.inf


@dataclasses.dataclass(frozen=True)
class RobotConfig:
  """Everything that defines one robot's real environment.

  Attributes:
    name: registry name.
    xml: file name inside ``envs/assets``.
    planar: True for robots whose base moves in the x-z plane only (slide x,
      slide z, hinge y root joints); False for a free-floating base.
    n_frames: physics steps per control step.
    episode_length: default control steps per episode.
    healthy_z: (low, high) base heights outside of which the robot has fallen.
    healthy_pitch: (low, high) base pitch (rad) outside of which it has fallen.
    standing_height: base height at reset (m).
    jump_height: rise above ``standing_height`` that ends a jump episode (m).
    reset_noise: scale of the uniform noise added to positions at reset and of
      the velocity noise.
    reset_velocity_noise: 'uniform' or 'normal', as in the brax env.
    mjx_options: (field, value) pairs of MuJoCo ``opt`` overridden before the
      model is put on the device (``FAST_NEWTON`` for every robot;
      ``XML_SOLVER``, empty, keeps the XML's); a tuple keeps the config
      hashable.
    velocity_frame: 'world' (the default) or, for a free base, 'heading':
      the frame of the base's horizontal velocity sensors and so of the walk's
      reward (``vel_fwd``, along the base's heading, as the paper's PyBullet
      robots measure it; see ``zsl_jax.envs.sensors``).
  """

  name: str
  xml: str
  planar: bool
  n_frames: int
  episode_length: int
  healthy_z: tuple[float, float]
  healthy_pitch: tuple[float, float]
  standing_height: float
  jump_height: float
  reset_noise: float
  reset_velocity_noise: str = 'uniform'
  mjx_options: tuple[tuple[str, int], ...] = ()
  velocity_frame: str = 'world'

  def __post_init__(self):
    sensors.check_velocity_frame(self.velocity_frame, self.planar, self.name)

  def replace(self, **changes) -> 'RobotConfig':
    return dataclasses.replace(self, **changes)


# brax's MJX settings for its heavier robots (see brax/envs/ant.py, humanoid.py),
# used here for all five. The values are MuJoCo enums spelled as ints so this
# module needs no mujoco import: mjSOL_NEWTON = 2, mjDSBL_EULERDAMP = 1 << 15.
#
# brax keeps the XML's solver for its planar robots (``XML_SOLVER``); we do
# not, by measurement: on one H200 the fast settings step hopper 9.3x,
# walker2d 7.4x and halfcheetah 7.7x faster at 16,384 envs (hopper 8.2M
# random steps/s), and on 32 envs x 200 random steps (CPU) the sensor
# statistics of the two agree (hopper: episode 51.0 vs 50.6 steps, z 1.172 +-
# 0.081 vs 1.170 +- 0.083, vel_x -0.43 +- 0.60 vs -0.45 +- 0.59; walker2d 18.4
# vs 18.3 steps; halfcheetah vel_x std 0.83 vs 0.76, z 0.625 vs 0.614).
# Under the same actions the two drift apart the way any two integrators of
# a contact-rich system do (hopper: normalised squared difference 1e-4 after
# one step, 0.08 after 50). benchmarks/RESULTS.md has the figures; pass
# ``mjx_options=XML_SOLVER`` to a robot's config for brax's planar settings.
FAST_NEWTON = (('solver', 2), ('disableflags', 1 << 15), ('iterations', 1),
               ('ls_iterations', 4))
XML_SOLVER: tuple[tuple[str, int], ...] = ()

ROBOTS: dict[str, RobotConfig] = {
    'hopper': RobotConfig(
        name='hopper', xml='hopper.xml', planar=True, n_frames=4,
        # The paper's (PyBullet's) fall rule, z > 0.8 and |pitch| < 1. brax's
        # |pitch| < 0.2 ends a random episode after ~25 steps (0.2 s), too
        # short for the self-model's 100-step training windows.
        episode_length=400, healthy_z=(0.8, INF), healthy_pitch=(-1.0, 1.0),
        standing_height=1.25, jump_height=0.3, reset_noise=5e-3,
        mjx_options=FAST_NEWTON),
    'halfcheetah': RobotConfig(
        name='halfcheetah', xml='half_cheetah.xml', planar=True, n_frames=5,
        # brax's halfcheetah never falls, and neither does ours: flipped on its
        # back it can still right itself.
        episode_length=200, healthy_z=(-INF, INF), healthy_pitch=(-INF, INF),
        standing_height=0.7, jump_height=0.3, reset_noise=0.1,
        reset_velocity_noise='normal', mjx_options=FAST_NEWTON),
    'walker2d': RobotConfig(
        name='walker2d', xml='walker2d.xml', planar=True, n_frames=4,
        episode_length=400, healthy_z=(0.8, 2.0), healthy_pitch=(-1.0, 1.0),
        standing_height=1.25, jump_height=0.3, reset_noise=5e-3,
        mjx_options=FAST_NEWTON),
    'ant': RobotConfig(
        name='ant', xml='ant.xml', planar=False, n_frames=5,
        # brax's ant range is (0.2, 1.0): 1.0 m would end any real jump, so the
        # upper bound is left to the jump task.
        episode_length=200, healthy_z=(0.2, INF), healthy_pitch=(-INF, INF),
        standing_height=0.75, jump_height=0.3, reset_noise=0.1,
        reset_velocity_noise='normal', mjx_options=FAST_NEWTON),
    'humanoid': RobotConfig(
        name='humanoid', xml='humanoid.xml', planar=False, n_frames=5,
        episode_length=300, healthy_z=(1.0, 2.0), healthy_pitch=(-INF, INF),
        standing_height=1.4, jump_height=0.3, reset_noise=1e-2,
        mjx_options=FAST_NEWTON),
}


def get_robot(name: str) -> RobotConfig:
  """Looks a robot up by name, listing the valid names when it is unknown."""
  try:
    return ROBOTS[name]
  except KeyError:
    raise ValueError(
        f'unknown robot {name!r}; valid robots: {", ".join(ROBOTS)}') from None
