"""PPO settings per robot, in one place.

The same :class:`PPOConfig` trains in the self-model env and in the real MJX
env, so the two are compared like for like. The policy is the paper's (two
fully connected layers of 64 units); the value net and the PPO constants are
brax's MJX locomotion settings scaled to the paper's budget of 1,000,000 env
steps per policy. ``tiny()`` is a CPU smoke-test preset (seconds, not hours).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from zsl_jax import envs as envs_lib


@dataclasses.dataclass(frozen=True)
class PPOConfig:
  """Everything ``train_policy`` passes to brax PPO.

  Attributes:
    num_timesteps: env steps of training (model or real steps).
    num_envs: parallel envs.
    batch_size: unrolls per minibatch; ``batch_size * num_minibatches`` must
      be a multiple of ``num_envs``.
    unroll_length: steps per unroll.
    num_minibatches: minibatches per PPO epoch.
    num_updates_per_batch: passes over each batch.
    learning_rate: Adam step size.
    entropy_cost: entropy bonus weight.
    discounting: discount factor.
    reward_scaling: rewards are multiplied by this before learning.
    episode_length: steps per episode; None: the robot's.
    normalize_observations: running mean/std normalisation of the obs.
    policy_hidden: policy net hidden sizes (the paper's 2 x 64).
    value_hidden: value net hidden sizes.
    activation: a name in ``brax.training.networks.ACTIVATION`` (saved by
      name so a checkpoint rebuilds the same net).
    max_grad_norm: gradient clipping; None for none.
    seed: PPO's seed (network init, env resets, sampling).
    num_evals: evaluations (progress calls) over training, the first at 0.
    num_eval_envs: episodes per evaluation.
    deterministic_eval: evaluate the policy's mode rather than samples.
    num_resets_per_eval: fresh resets of every env between evaluations.
      brax's auto-reset restarts each env slot from its *first* initial state
      forever, so with 0 PPO sees only ``num_envs`` start states; resets add
      more (cheap in the model env) but cut running episodes short, and they
      inflate brax's ``training/sps`` (we time steps ourselves).
  """

  num_timesteps: int = 1_000_000
  num_envs: int = 256
  batch_size: int = 256
  unroll_length: int = 10
  num_minibatches: int = 8
  num_updates_per_batch: int = 4
  learning_rate: float = 3e-4
  entropy_cost: float = 1e-2
  discounting: float = 0.97
  reward_scaling: float = 1.0
  episode_length: int | None = None
  normalize_observations: bool = True
  policy_hidden: tuple[int, ...] = (64, 64)
  value_hidden: tuple[int, ...] = (256, 256)
  activation: str = 'swish'
  max_grad_norm: float | None = 1.0
  seed: int = 0
  num_evals: int = 10
  num_eval_envs: int = 64
  deterministic_eval: bool = True
  num_resets_per_eval: int = 0

  def replace(self, **changes) -> 'PPOConfig':
    return dataclasses.replace(self, **changes)

  def to_json(self) -> dict[str, Any]:
    return dataclasses.asdict(self)

  @classmethod
  def from_json(cls, d: dict[str, Any]) -> 'PPOConfig':
    d = dict(d)
    for k in ('policy_hidden', 'value_hidden'):
      if k in d:
        d[k] = tuple(d[k])
    return cls(**d)

  def steps_per_epoch(self) -> int:
    """Env steps per PPO training step (one batch of unrolls)."""
    return self.batch_size * self.num_minibatches * self.unroll_length

  def validate(self) -> None:
    """Raises ValueError on settings brax would reject deep inside jit."""
    for k in ('num_timesteps', 'num_envs', 'batch_size', 'unroll_length',
              'num_minibatches', 'num_updates_per_batch', 'num_evals',
              'num_eval_envs'):
      v = getattr(self, k)
      if not isinstance(v, int) or v < (0 if k == 'num_timesteps' else 1):
        raise ValueError(f'{k} must be a positive integer, got {v!r}')
    if not isinstance(self.num_resets_per_eval, int) or \
        self.num_resets_per_eval < 0:
      raise ValueError('num_resets_per_eval must be a non-negative integer, '
                       f'got {self.num_resets_per_eval!r}')
    if (self.batch_size * self.num_minibatches) % self.num_envs:
      raise ValueError(
          f'batch_size * num_minibatches ({self.batch_size} * '
          f'{self.num_minibatches}) must be a multiple of num_envs '
          f'({self.num_envs})')
    if self.episode_length is not None and self.episode_length < 1:
      raise ValueError(f'episode_length must be positive, got '
                       f'{self.episode_length}')


# Per-robot departures from the defaults. Humanoid has a larger state and a
# harder balance problem: a wider value net and more steps.
_ROBOT_OVERRIDES: dict[str, dict[str, Any]] = {
    'hopper': {},
    'halfcheetah': {},
    'walker2d': {},
    'ant': {},
    'humanoid': {'num_timesteps': 2_000_000, 'value_hidden': (256, 256, 256)},
}


def ppo_config(robot: str, **overrides) -> PPOConfig:
  """The PPO settings of a robot, with overrides.

  Args:
    robot: a robot name.
    **overrides: PPOConfig fields to change.

  Returns:
    The config; ``episode_length`` defaults to the robot's.
  """
  robot_cfg = envs_lib.get_robot(robot)
  fields = {f.name for f in dataclasses.fields(PPOConfig)}
  unknown = set(overrides) - fields
  if unknown:
    raise ValueError(f'unknown PPO settings {sorted(unknown)}; valid: '
                     f'{sorted(fields)}')
  kwargs = dict(_ROBOT_OVERRIDES.get(robot, {}))
  kwargs.setdefault('episode_length', robot_cfg.episode_length)
  kwargs.update(overrides)
  cfg = PPOConfig(**kwargs)
  cfg.validate()
  return cfg


def parse_overrides(items: list[str]) -> dict[str, Any]:
  """``['num_envs=1024', 'policy_hidden=128,128']`` -> PPOConfig changes.

  Each value takes the type of the field's default (an int field refuses
  ``0.5``; ``none`` sets a field whose default may be None to None).

  Raises:
    ValueError: not KEY=VALUE, an unknown field, or a value of a wrong type.
  """
  fields = {f.name: f.default for f in dataclasses.fields(PPOConfig)}
  nullable = {'episode_length', 'max_grad_norm'}
  out: dict[str, Any] = {}
  for item in items:
    key, sep, text = item.partition('=')
    key, text = key.strip(), text.strip()
    if not sep or not key:
      raise ValueError(f'PPO override {item!r} is not KEY=VALUE')
    if key not in fields:
      raise ValueError(f'unknown PPO setting {key!r}; valid: '
                       f'{sorted(fields)}')
    default = fields[key]
    try:
      if text.lower() == 'none' and key in nullable:
        value = None
      elif isinstance(default, bool):
        if text.lower() not in ('true', 'false', '1', '0'):
          raise ValueError
        value = text.lower() in ('true', '1')
      elif isinstance(default, tuple):
        value = tuple(int(w) for w in text.split(',') if w.strip())
      elif isinstance(default, str):
        value = text
      elif isinstance(default, float) or key == 'max_grad_norm':
        value = float(text)
      else:  # int fields (episode_length's default None is an int field)
        value = int(text)
    except ValueError:
      raise ValueError(f'PPO setting {key}: cannot read {text!r} as '
                       f'{type(default).__name__ if default is not None else "int"}'
                       ) from None
    out[key] = value
  return out


def tiny(**overrides) -> PPOConfig:
  """A CPU smoke-test preset: two PPO epochs of 80 steps on 8 envs."""
  kwargs = dict(num_timesteps=160, num_envs=8, batch_size=8, unroll_length=5,
                num_minibatches=2, num_updates_per_batch=1, episode_length=20,
                num_evals=2, num_eval_envs=4, value_hidden=(32, 32))
  kwargs.update(overrides)
  cfg = PPOConfig(**kwargs)
  cfg.validate()
  return cfg


def small(robot: str, **overrides) -> PPOConfig:
  """CPU-sized settings for ``zsl run`` on a laptop: a couple of minutes."""
  robot_cfg = envs_lib.get_robot(robot)
  kwargs = dict(num_timesteps=20_480, num_envs=32, batch_size=32,
                unroll_length=10, num_minibatches=8, num_updates_per_batch=2,
                episode_length=min(robot_cfg.episode_length, 100), num_evals=3,
                num_eval_envs=16)
  kwargs.update(overrides)
  cfg = PPOConfig(**kwargs)
  cfg.validate()
  return cfg
