"""``zsl collect``: random-rollout data to a ``.npz`` file."""

from __future__ import annotations

import argparse
import os


def positive_int(text: str) -> int:
  """argparse type: a positive integer (refuses 0 and negatives)."""
  try:
    value = int(text)
  except ValueError:
    raise argparse.ArgumentTypeError(f'{text!r} is not an integer') from None
  if value <= 0:
    raise argparse.ArgumentTypeError(f'must be positive, got {value}')
  return value


def correlation(text: str) -> float | tuple[float, ...]:
  """argparse type: a correlation in [0, 1), or a comma-separated list."""
  values = []
  for part in text.split(','):
    try:
      values.append(float(part))
    except ValueError:
      raise argparse.ArgumentTypeError(f'{part!r} is not a number') from None
  from zsl_jax.data import env_correlations  # the one range rule
  try:
    env_correlations(values, len(values))
  except ValueError as e:
    raise argparse.ArgumentTypeError(str(e)) from None
  return values[0] if len(values) == 1 else tuple(values)


def fill_defaults(parser: argparse.ArgumentParser, args: argparse.Namespace,
                  values: dict) -> argparse.Namespace:
  """Sets each of ``values`` on ``args`` where the user kept the parser's
  default (a preset such as ``--tiny`` that explicit flags still override).

  Returns:
    The parser's defaults, for presets that need more than this.
  """
  defaults = parser.parse_args([])
  for k, v in values.items():
    if getattr(args, k) == getattr(defaults, k):
      setattr(args, k, v)
  return defaults


def choice_of(registry: dict, kind: str):
  """argparse type: a registry name; unknown names list the valid ones."""

  def parse(text: str) -> str:
    if text not in registry:
      raise argparse.ArgumentTypeError(
          f'unknown {kind} {text!r}; valid {kind}s: {", ".join(registry)}')
    return text

  return parse


def add_velocity_frame_arg(p: argparse.ArgumentParser) -> None:
  """--velocity-frame: the frame of a free base's horizontal velocities."""
  from zsl_jax import envs
  p.add_argument('--velocity-frame', choices=envs.VELOCITY_FRAMES,
                 default=None,
                 help="ant, humanoid: 'heading' measures the base's "
                 'horizontal velocity along and across the way it faces '
                 "(vel_fwd, vel_side, as the paper's PyBullet robots do; "
                 'the walk then rewards vel_fwd) instead of along world x '
                 "and y ('world', the default). The self-model and policies "
                 'read the frame from the data')


def register(sub) -> None:
  from zsl_jax import envs
  p = sub.add_parser(
      'collect', help='collect random-action rollouts of a robot',
      description='Steps NUM_ENVS copies of a robot with uniform random '
      'actions, or a trained policy\'s (--policy), all in vmap on whatever '
      'device jax has, and saves every transition to one .npz file.')
  p.add_argument('--robot', required=True, type=choice_of(envs.ROBOTS, 'robot'),
                 help=f'one of: {", ".join(envs.ROBOTS)}')
  p.add_argument('--steps', type=positive_int, default=105_000,
                 help='transitions to collect (default 105,000: the paper\'s '
                 '100,000 for training and 5,000 for validation)')
  p.add_argument('--envs', type=positive_int, default=None,
                 help='envs stepped in parallel (default: steps / 1000, at '
                 'least 1)')
  p.add_argument('--episode-length', type=positive_int, default=None,
                 help='steps before a reset (default: the robot\'s, see '
                 'zsl_jax.envs.robots)')
  p.add_argument('--action-correlation', type=correlation, default=0.0,
                 metavar='RHO',
                 help='0 (default): independent uniform actions, as in the '
                 'paper; RHO in (0, 1): uniform actions correlated over about '
                 '1 / (1 - RHO) steps, so the data holds sustained pushes too; '
                 'a list such as 0,0.9 deals its values out over the envs')
  add_velocity_frame_arg(p)
  p.add_argument('--policy', default=None, metavar='DIR',
                 help='act with this trained policy (zsl train --out, or a '
                 'saved policy folder) instead of random actions: its sampled '
                 'actions, PPO\'s exploration noise included, so the data '
                 'covers the states it drives the robot to (join it to a '
                 'random dataset with zsl merge, then fit again)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--out', required=True, help='output .npz file')
  p.add_argument('--force', action='store_true',
                 help='overwrite an existing output file')
  p.add_argument('--no-progress', action='store_true')
  p.set_defaults(func=run)

  m = sub.add_parser(
      'merge', help='join datasets of one robot into one file',
      description='Stacks the rows of several datasets (random ones, a '
      'policy\'s) of one robot and sensor layout, with as many steps per '
      'row, into one .npz file that zsl fit reads like any other.')
  m.add_argument('inputs', nargs='+', help='dataset .npz files')
  m.add_argument('--out', required=True, help='output .npz file')
  m.add_argument('--force', action='store_true',
                 help='overwrite an existing output file')
  m.set_defaults(func=run_merge)


def new_output(args) -> str:
  """``--out`` with its ``.npz``; refuses an existing file without
  ``--force`` before any work is spent on it."""
  out = args.out if args.out.endswith('.npz') else args.out + '.npz'
  if os.path.exists(out) and not args.force:
    raise FileExistsError(f'{out} exists; pass --force to overwrite it')
  return out


def run(args) -> int:
  from zsl_jax import data
  out = new_output(args)  # before spending minutes collecting
  num_envs = args.envs or max(1, args.steps // 1000)
  # None keeps the robot's own episode length and frame (RobotEnv's rule).
  ds = data.collect(args.robot, args.steps, num_envs=num_envs, seed=args.seed,
                    action_correlation=args.action_correlation,
                    policy=args.policy,
                    progress=not args.no_progress,
                    episode_length=args.episode_length,
                    velocity_frame=args.velocity_frame)
  path = ds.save(out, force=args.force)
  size_mb = os.path.getsize(path) / 2**20
  print(f'{args.robot}: {ds.num_tuples:,} transitions in {ds.num_envs} envs x '
        f'{ds.steps_per_env} steps, {ds.num_episodes:,} episodes, '
        f'{int(ds.terminated.sum()):,} falls, '
        f'{ds.meta["collect_seconds"]:.1f} s -> {path} ({size_mb:.1f} MiB)')
  return 0


def run_merge(args) -> int:
  from zsl_jax import data
  out = new_output(args)
  ds = data.concatenate([data.load(p) for p in args.inputs])
  path = ds.save(out, force=args.force)
  print(f'{ds.robot}: {ds.num_tuples:,} transitions in {ds.num_envs} rows '
        f'({" + ".join(str(p["num_envs"]) for p in ds.meta["parts"])}) x '
        f'{ds.steps_per_env} steps -> {path}')
  return 0
