"""``zsl train``, ``zsl eval`` and ``zsl run`` (the whole pipeline).

``zsl run`` does what the paper does, in one run directory::

  collect random data -> fit the self-model -> PPO per task in the model
  -> evaluate every policy in MJX -> summary.json + plots

On CPU (``jax.default_backend() == 'cpu'``) the defaults are small enough to
finish in minutes; on an accelerator they are the paper's (100,000 random
tuples, 100-step training windows, 1,000,000 PPO steps per task).
``--preset {tiny,cpu-small,paper}`` picks either on any machine (the paper's
sizes on a CPU take hours); options you set override the preset's.

``--members K`` fits an ensemble instead of one model; ``--member``,
``--disagreement-penalty``, ``--penalty-floor``, ``--disagreement-threshold``,
``--halt-penalty``, ``--dataset-starts``, ``--fall-margin`` and
``--fall-penalty`` (also flags of ``zsl train``) set the model env's
uncertainty options (``zsl_jax.policy.model_env``); the last three need no
ensemble.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time
from typing import Any

from zsl_jax.data_cli import choice_of, correlation, positive_int


def _tasks(text: str) -> list[str]:
  from zsl_jax import envs
  tasks = [t.strip() for t in text.split(',') if t.strip()]
  if not tasks:
    raise argparse.ArgumentTypeError('no task given')
  for t in tasks:
    if t not in envs.TASKS:
      raise argparse.ArgumentTypeError(
          f'unknown task {t!r}; valid tasks: {", ".join(envs.TASKS)}')
  return tasks


# ModelEnv options with a flag of the same name; None defaults mean "not
# given", so the env's own defaults stand.
# The first six act on the members' disagreement, so they need K >= 2.
_ENSEMBLE_OPTIONS = ('member', 'disagreement_penalty', 'penalty_floor',
                     'reward_penalty', 'disagreement_threshold',
                     'halt_penalty')
_MODEL_ENV_OPTIONS = _ENSEMBLE_OPTIONS + ('dataset_starts', 'fall_margin',
                                          'fall_penalty')


def fall_margin(text: str) -> tuple[float, float]:
  """'H,P' (metres, radians) -> (H, P), both >= 0."""
  from zsl_jax.policy.model_env import check_fall_margin
  try:
    return check_fall_margin([float(v) for v in text.split(',')])
  except ValueError:
    raise argparse.ArgumentTypeError(
        f'expected HEIGHT,PITCH (two numbers >= 0, e.g. 0.1,0.3), got '
        f'{text!r}') from None


def add_model_env_args(p, member_only: bool = False) -> None:
  """ModelEnv's options as flags (read back by :func:`model_env_options`);
  ``member_only``: just ``--member`` (evaluation reads no other)."""
  from zsl_jax.policy.model_env import MEMBERS
  g = p.add_argument_group(
      'uncertainty in the model env (ensembles: zsl fit --members K)')
  g.add_argument('--member', choices=MEMBERS, default=None,
                 help='whose prediction the policy sees: the members\' '
                 'mean (default), one member drawn per episode or per step')
  if member_only:
    return
  g.add_argument('--disagreement-penalty', type=float, default=None,
                 help='reward -= this x the members\' disagreement (mean '
                 'over dims of their std, normalised units; MOPO)')
  g.add_argument('--penalty-floor', type=float, default=None,
                 help='charge only the disagreement above this (zsl fit '
                 'reports its quantiles on validation data); default 0')
  g.add_argument('--reward-penalty', type=float, default=None,
                 help='reward -= this x the std across members of the task '
                 'reward each member predicts (a lower confidence bound on '
                 'the reward itself)')
  g.add_argument('--disagreement-threshold', type=float, default=None,
                 help='end an episode where the disagreement passes this '
                 '(MOReL); zsl fit reports its scale on validation data')
  g.add_argument('--halt-penalty', type=float, default=None,
                 help='reward of the step the threshold ends (negated; '
                 'default 0)')
  g.add_argument('--dataset-starts', type=float, default=None,
                 help='fraction of episodes started from states of the '
                 'dataset (needs the data) instead of real resets')
  g.add_argument('--fall-margin', type=fall_margin, default=None,
                 metavar='HEIGHT,PITCH',
                 help='in the model only, end episodes this close (m, rad) '
                 'to the edges of the robot\'s fall rule (e.g. 0.1,0.3): '
                 'keeps policies off the edge where small model errors '
                 'decide the fall')
  g.add_argument('--fall-penalty', type=float, default=None,
                 help='in the model only, reward -= this on the step the '
                 'robot falls, so that under a disagreement penalty an '
                 'early fall does not pay; default 0')


def model_env_options(args) -> dict[str, Any]:
  """The ModelEnv options the user set (only those: the rest keep the
  env's defaults)."""
  return {k: getattr(args, k) for k in _MODEL_ENV_OPTIONS
          if getattr(args, k, None) is not None}


def add_fall_head_arg(p) -> None:
  """``--fall-head PATH`` (zsl train and eval; read by :func:`fall_head_of`)."""
  p.add_argument('--fall-head', default=None, metavar='PATH',
                 help='a fall head (.npz) of this model: model episodes also '
                 'end with its fall probability (zsl train fits one there '
                 'from --data if the file is missing)')


def fall_head_of(args, model, dataset=None):
  """The ``--fall-head`` file's head (None without the flag); fitted on
  ``dataset`` (its rows split 20 : 1 for the held-out record) and written
  there if the file is missing and a dataset is given."""
  path = getattr(args, 'fall_head', None)
  if not path:
    return None
  from zsl_jax.selfmodel.fall_head import load_or_fit
  if dataset is None and not os.path.exists(path):
    raise FileNotFoundError(f'--fall-head {path} does not exist; pass --data '
                            '(the model\'s training data) to fit it there')
  train, val = (dataset.split(num_val_envs=max(1, round(dataset.num_envs /
                                                          21)))
                if dataset is not None else (None, None))
  head, record = load_or_fit(path, model, train, val)
  if not record['cached']:
    print(f'fall head: held-out AUC {record["val_auc"]}, fall rate '
          f'{record["val_fall_rate"]:.4f} per step -> {path}')
  return head


def check_ensemble_options(env_options: dict[str, Any], members: int
                           ) -> None:
  """Raises ValueError if an option that reads the members' disagreement is
  set for a single model (``members`` < 2)."""
  keys = set(env_options) & set(_ENSEMBLE_OPTIONS) if members < 2 else ()
  if keys:
    raise ValueError(f'{", ".join(sorted(keys))} need an ensemble: pass '
                     '--members K (K >= 2)')


def _add_ppo_args(p) -> None:
  p.add_argument('--steps', type=positive_int, default=None,
                 help='PPO env steps per policy (default: the robot\'s, or '
                 'small on CPU)')
  p.add_argument('--ppo', action='append', default=[], metavar='KEY=VALUE',
                 help='override a PPOConfig field, repeatable (e.g. --ppo '
                 'episode_length=100 --ppo num_envs=1024 --ppo '
                 'policy_hidden=128,128); see zsl_jax.policy.config')
  p.add_argument('--tiny', action='store_true',
                 help='smoke-test sizes (seconds of training, useless policy);'
                 ' = --preset tiny')
  p.add_argument('--preset', choices=PRESETS, default=None,
                 help='the sizes the other options start from: tiny, '
                 'cpu-small (the default on a CPU: minutes) or paper (the '
                 'default on an accelerator: the paper\'s sizes)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--no-progress', action='store_true')


def register(sub) -> None:
  from zsl_jax import envs
  robots = choice_of(envs.ROBOTS, 'robot')

  p = sub.add_parser('train', help='train a PPO policy inside a self-model',
                     description='Trains a policy for TASK in the self-model '
                     'env (no physics) and saves it with orbax.')
  p.add_argument('--model', required=True, help='self-model folder')
  p.add_argument('--task', required=True, help=f'one of: {", ".join(envs.TASKS)}')
  p.add_argument('--robot', type=robots, default=None,
                 help='check the model is of this robot')
  p.add_argument('--out', default=None,
                 help='run folder (default: beside the model, policy_TASK)')
  p.add_argument('--reset', choices=('mjx', 'dataset'), default='mjx',
                 help='initial states: MJX reset draws or a dataset\'s starts')
  p.add_argument('--data', default=None, help='dataset for --reset dataset')
  p.add_argument('--resume', action='store_true',
                 help='continue from the run folder\'s last checkpoint')
  p.add_argument('--eval-in-mjx', action='store_true',
                 help='learning-curve evaluations on the real robot instead '
                 'of in the model (slower: MJX physics)')
  add_model_env_args(p)
  add_fall_head_arg(p)
  _add_ppo_args(p)
  p.set_defaults(func=run_train)

  p = sub.add_parser('eval', help='evaluate a policy in MJX',
                     description='Rolls a saved policy out on the real robot '
                     '(and, with --model, in the self-model) and prints JSON.')
  p.add_argument('--policy', required=True,
                 help='a saved policy, or the zsl train --out folder holding it')
  p.add_argument('--robot', required=True, type=robots)
  p.add_argument('--task', required=True)
  p.add_argument('--model', default=None,
                 help='self-model: also report the return it predicts')
  add_model_env_args(p, member_only=True)
  add_fall_head_arg(p)
  p.add_argument('--episodes', type=positive_int, default=16)
  p.add_argument('--episode-length', type=positive_int, default=None)
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--out', default=None, help='write the JSON here too')
  p.set_defaults(func=run_eval)

  p = sub.add_parser('run', help='the whole pipeline: collect, fit, train, '
                     'evaluate', description=__doc__,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
  p.add_argument('--robot', required=True, type=robots)
  p.add_argument('--tasks', type=_tasks, default=['walk', 'jump'],
                 help='comma-separated tasks (default walk,jump)')
  p.add_argument('--out', default=None, help='run folder (default runs/ROBOT)')
  p.add_argument('--data-steps', type=positive_int, default=None,
                 help='random transitions to collect')
  p.add_argument('--data', default=None, metavar='NPZ',
                 help='fit this dataset (from zsl collect) instead of '
                 'collecting one, so that the runs compared see the same '
                 'tuples (a GPU does not repeat a collection from its '
                 'seed); its size, actions and velocity frame are the '
                 "file's")
  p.add_argument('--action-correlation', type=correlation, default=0.0,
                 metavar='RHO', help='random actions correlated over ~1 / '
                 '(1 - RHO) steps (see zsl collect); default 0, the paper\'s '
                 'independent draws')
  from zsl_jax.data_cli import add_velocity_frame_arg
  add_velocity_frame_arg(p)
  p.add_argument('--episodes', type=positive_int, default=None,
                 help='evaluation episodes per policy')
  p.add_argument('--force', action='store_true',
                 help='reuse a run folder that already has a summary.json')
  from zsl_jax.selfmodel.cli import add_config_args, add_ensemble_args
  add_ensemble_args(p)
  p.add_argument('--fall-head', action='store_true',
                 help='after the fit, fit the model a fall head on the same '
                 'data (MODEL/fall_head.npz) and end model episodes with '
                 'its fall probability, in PPO and in the forecasts')
  add_config_args(p.add_argument_group(
      'self-model fit (override the preset\'s sizes; see zsl fit)'),
      prefix='fit-', ensemble=False)
  add_model_env_args(p)
  _add_ppo_args(p)
  p.set_defaults(func=run_pipeline)


# -- sizes ----------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class PipelineSizes:
  """How big each stage of ``zsl run`` is."""

  data_steps: int
  data_envs: int
  model_config: dict[str, Any]
  fit_config: dict[str, Any]
  episodes: int
  eval_episode_length: int | None
  preset: str


PRESETS = ('tiny', 'cpu-small', 'paper')


def preset_of(args, backend: str | None = None) -> str:
  """The preset a command runs at: ``--preset``/``--tiny``, else by backend.

  Raises:
    ValueError: ``--tiny`` beside another ``--preset``.
  """
  preset = getattr(args, 'preset', None)
  if getattr(args, 'tiny', False):
    if preset not in (None, 'tiny'):
      raise ValueError(f'--tiny and --preset {preset} disagree; pass one')
    return 'tiny'
  return preset or default_preset(backend)


def default_preset(backend: str | None = None) -> str:
  """``cpu-small`` on a CPU (minutes), ``paper`` on an accelerator."""
  import jax
  return 'cpu-small' if (backend or jax.default_backend()) == 'cpu' \
      else 'paper'


def pipeline_sizes(robot: str, preset: str | None = None,
                   backend: str | None = None) -> PipelineSizes:
  """The stage sizes of a preset (``PRESETS``).

  Args:
    robot: the robot (the sizes are the same for all five today).
    preset: one of ``PRESETS``; default :func:`default_preset`.
    backend: what the default preset follows (default jax's).
  """
  preset = preset or default_preset(backend)
  if preset not in PRESETS:
    raise ValueError(f'unknown preset {preset!r}; valid: {", ".join(PRESETS)}')
  if preset == 'tiny':
    return PipelineSizes(
        data_steps=2_000, data_envs=20,
        model_config={'hidden_size': 32, 'decoder_layers': (32,)},
        fit_config={'seq_len': 10, 'batch_size': 32, 'max_epochs': 2,
                    'windows_per_epoch': 256, 'val_windows': 128,
                    'val_batch_size': 128, 'patience': 2},
        episodes=4, eval_episode_length=20, preset='tiny')
  if preset == 'cpu-small':
    return PipelineSizes(
        data_steps=20_000, data_envs=40,
        model_config={'hidden_size': 64, 'decoder_layers': (64,)},
        fit_config={'seq_len': 50, 'batch_size': 64, 'max_epochs': 5,
                    'windows_per_epoch': 2_048, 'val_windows': 512,
                    'val_batch_size': 256},
        episodes=8, eval_episode_length=100, preset='cpu-small')
  # The paper: 100,000 random tuples for training (+5% validation) and
  # 100-step open-loop windows.
  return PipelineSizes(
      data_steps=105_000, data_envs=105, model_config={},
      fit_config={'seq_len': 100}, episodes=16, eval_episode_length=None,
      preset='paper')


def _ppo_config(robot: str, args, backend: str | None = None):
  from zsl_jax.policy import config as cfg
  preset = preset_of(args, backend)
  if preset == 'tiny':
    c = cfg.tiny(seed=args.seed)
  elif preset == 'cpu-small':
    c = cfg.small(robot, seed=args.seed)
  else:
    c = cfg.ppo_config(robot, seed=args.seed)
  if args.steps:
    c = c.replace(num_timesteps=args.steps)
  c = c.replace(**cfg.parse_overrides(getattr(args, 'ppo', [])))
  c.validate()
  return c


def _load_model(path: str):
  """A SelfModel or an EnsembleModel, whichever the folder holds."""
  from zsl_jax import selfmodel
  if not os.path.exists(path):
    raise FileNotFoundError(f'no self-model at {path}')
  return selfmodel.load(path)


# -- commands -------------------------------------------------------------------
def run_train(args) -> int:
  from zsl_jax import data as data_lib
  from zsl_jax import envs
  from zsl_jax.policy.model_env import ModelEnv
  from zsl_jax.policy.train import train_policy
  envs.get_task(args.task)  # unknown task: fail before loading anything
  model = _load_model(args.model)
  robot = args.robot or model.config.robot
  dataset = data_lib.load(args.data) if args.data else None
  head = fall_head_of(args, model, dataset)
  env = ModelEnv(model, robot, args.task, reset=args.reset, dataset=dataset,
                 **model_env_options(args),
                 **({'fall_head': head} if head is not None else {}))
  config = _ppo_config(robot, args)
  out = args.out or os.path.join(
      os.path.dirname(os.path.abspath(args.model.rstrip('/'))),
      f'policy_{args.task}')
  artifact, history = train_policy(
      env, config, progress=not args.no_progress, out_dir=out,
      resume=args.resume, eval_env=env.real_env if args.eval_in_mjx else None)
  last = history[-1] if history else {}
  print(f'{robot}/{args.task}: {artifact.meta["num_timesteps"]:,} model steps'
        f' in {artifact.meta["train_seconds"]:.1f} s, model return '
        f'{last.get("eval/episode_reward", float("nan")):.3g} -> '
        f'{os.path.join(out, "policy")}')
  return 0


def run_eval(args) -> int:
  from zsl_jax.policy.evaluate import evaluate, json_summary
  model = _load_model(args.model) if args.model else None
  options = model_env_options(args)
  if args.fall_head:
    if model is None:
      raise ValueError('--fall-head needs --model: it is part of the '
                       'model\'s forecast')
    options['fall_head'] = fall_head_of(args, model)
  res = json_summary(evaluate(args.policy, args.robot, args.task,
                              episodes=args.episodes, seed=args.seed,
                              episode_length=args.episode_length,
                              self_model=model,
                              model_env_options=options))
  text = json.dumps(res, indent=1)
  print(text)
  if args.out:
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, 'w') as f:
      f.write(text)
  return 0


def pipeline_data(args, sizes: PipelineSizes, out: str, progress: bool):
  """``zsl run``'s random data: ``--data`` loaded, else collected into
  ``OUT/data.npz``.

  Returns:
    (dataset, its summary entry: path, sizes, actions, velocity frame and
    fingerprint).

  Raises:
    ValueError: ``--data`` holds another robot's data, or is given with an
      option that would have shaped a collection (``--data-steps``,
      ``--action-correlation``, a ``--velocity-frame`` the file lacks).
  """
  from zsl_jax import data as data_lib
  if args.data:
    ds = data_lib.load(args.data, robot=args.robot)
    frame = ds.velocity_frame
    clash = [flag for flag, given in (
        ('--data-steps', args.data_steps is not None),
        ('--action-correlation', args.action_correlation != 0.0),
        (f'--velocity-frame {args.velocity_frame}',
         args.velocity_frame not in (None, frame))) if given]
    if clash:
      raise ValueError(f'{", ".join(clash)}: the data come from {args.data} '
                       f'({ds.num_tuples:,} tuples, {frame} frame); drop '
                       'the flag or collect anew without --data')
    path = os.path.abspath(args.data)
    correlation = ds.meta.get('action_correlation', 0.0)
  else:
    frame = args.velocity_frame or 'world'
    ds = data_lib.collect(args.robot, args.data_steps or sizes.data_steps,
                          num_envs=sizes.data_envs, seed=args.seed,
                          progress=progress,
                          action_correlation=args.action_correlation,
                          velocity_frame=frame)
    path = ds.save(os.path.join(out, 'data.npz'), force=True)
    correlation = args.action_correlation
  return ds, {'path': path, 'collected': not args.data,
              'num_tuples': ds.num_tuples, 'num_episodes': ds.num_episodes,
              'action_correlation': correlation, 'velocity_frame': frame,
              'fingerprint': ds.fingerprint()}


def run_pipeline(args) -> int:
  """collect -> fit -> PPO per task in the model -> MJX evaluation."""
  import jax
  from zsl_jax import data as data_lib
  from zsl_jax.policy import plots
  from zsl_jax.policy.evaluate import evaluate, json_summary
  from zsl_jax.policy.model_env import ModelEnv
  from zsl_jax.jsonio import plain
  from zsl_jax.policy.train import enable_compilation_cache, train_policy
  from zsl_jax.selfmodel import (FitConfig, SelfModelConfig, fit,
                                fit_ensemble, fit_outcome)
  from zsl_jax.selfmodel.cli import config_overrides

  env_options = model_env_options(args)
  check_ensemble_options(env_options, args.members)
  out = os.path.abspath(args.out or os.path.join('runs', args.robot))
  if os.path.exists(os.path.join(out, 'summary.json')) and not args.force:
    raise FileExistsError(f'{out} holds a finished run; pass --force or '
                          'another --out')
  if args.force:
    # A fit resumes from its folder and refuses other data: start clean.
    import shutil
    for name in ['model'] + [f'policy_{t}' for t in args.tasks]:
      shutil.rmtree(os.path.join(out, name), ignore_errors=True)
  os.makedirs(out, exist_ok=True)
  enable_compilation_cache()
  backend = jax.default_backend()
  sizes = pipeline_sizes(args.robot, preset=preset_of(args, backend))
  ppo = _ppo_config(args.robot, args, backend)
  episodes = args.episodes or sizes.episodes
  progress = not args.no_progress
  timings: dict[str, float] = {}
  summary: dict[str, Any] = {
      'robot': args.robot, 'tasks': args.tasks,
      # Where it ran and with what, so that a summary names its own card.
      **data_lib.where_run(), 'versions': data_lib.versions(),
      'preset': sizes.preset, 'sizes': dataclasses.asdict(sizes),
      'ppo_config': ppo.to_json(), 'seed': args.seed,
      'members': args.members, 'bootstrap': bool(args.bootstrap),
      'model_env_options': env_options}

  # 1. Random data.
  t = time.perf_counter()
  ds, summary['data'] = pipeline_data(args, sizes, out, progress)
  summary['velocity_frame'] = summary['data']['velocity_frame']
  timings['collect_s'] = time.perf_counter() - t
  if args.data:
    print(f'[1/4] loaded {ds.num_tuples:,} random transitions from '
          f'{args.data}')
  else:
    print(f'[1/4] collected {ds.num_tuples:,} random transitions '
          f'({timings["collect_s"]:.0f} s)')

  # 2. The self-model.
  t = time.perf_counter()
  train, val = ds.split(seed=args.seed)
  model_dir = os.path.join(out, 'model')
  model_kw, fit_kw = config_overrides(args, prefix='fit-')
  model_config = SelfModelConfig(**{**sizes.model_config, **model_kw})
  fit_config = FitConfig(seed=args.seed, **{**sizes.fit_config, **fit_kw})
  summary['fit_config'] = fit_config.to_dict()
  if args.members > 1 or args.bootstrap:
    model, fit_hist = fit_ensemble(
        train, val, model_config, fit_config, num_members=args.members,
        bootstrap=args.bootstrap, out_dir=model_dir, progress=progress)
  else:
    model, fit_hist = fit(train, val, model_config, fit_config,
                          out_dir=model_dir, progress=progress)
  timings['fit_s'] = time.perf_counter() - t
  # The fitted model's config: the one passed to the fit has no robot,
  # sensors or sizes yet (the fit fills them in from the data).
  summary['model_config'] = model.config.to_dict()
  # A resumed fit's fit_s counts this process only (resumed_from says).
  summary['model'] = {'path': model_dir, **fit_outcome(fit_hist)}
  resumed = fit_hist.get('resumed_from')
  print(f'[2/4] fitted the self-model'
        f'{f" ensemble of {args.members}" if args.members > 1 else ""} '
        f'({timings["fit_s"]:.0f} s'
        f'{f", resumed after epoch {resumed}" if resumed is not None else ""})')

  # The fall head is part of the model's prediction: PPO's env and the
  # forecasts both get it.
  with_head: dict[str, Any] = {}
  if args.fall_head:
    from zsl_jax.selfmodel.fall_head import FallHeadConfig, fit_and_save
    # Fit anew: a resumed model fit changed the model an old head read.
    head_config = (FallHeadConfig.tiny(fit_config.seq_len)
                   if sizes.preset == 'tiny' else FallHeadConfig())
    head, head_record = fit_and_save(
        model, train, val, head_config,
        os.path.join(model_dir, 'fall_head.npz'))
    summary['fall_head'] = head_record
    with_head = {'fall_head': head}
    print(f'[2/4] fitted the fall head: held-out AUC '
          f'{head_record.get("val_auc")}, {head_record["fit_s"]:.0f} s')

  # 3. One policy per task, trained in the model.
  histories, results, artifacts, train_times = {}, {}, {}, {}
  summary['tasks_results'] = {}
  for task in args.tasks:
    t = time.perf_counter()
    env = ModelEnv(model, args.robot, task, dataset=train, **env_options,
                   **with_head)
    artifacts[task], histories[task] = train_policy(
        env, ppo, progress=progress,
        out_dir=os.path.join(out, f'policy_{task}'))
    train_times[task] = time.perf_counter() - t
    print(f'[3/4] {task}: trained {train_times[task]:.0f} s')

  # 4. Each judged in MJX, with the other tasks' policies under its rule
  # (a jump episode ends at the jump height, whichever policy acts).
  for task in args.tasks:
    artifact, hist = artifacts[task], histories[task]
    t = time.perf_counter()
    # The model's prediction with the member choice it trained under (no
    # penalty or halts: those shape the training, not the prediction).
    res = evaluate(artifact, args.robot, task, episodes=episodes,
                   seed=args.seed, episode_length=sizes.eval_episode_length,
                   self_model=model, model_env_options={
                       **{k: v for k, v in env_options.items()
                          if k == 'member'}, **with_head},
                   others={u: artifacts[u] for u in args.tasks if u != task})
    eval_s = time.perf_counter() - t
    results[task] = res
    summary['tasks_results'][task] = {
        'policy_path': os.path.join(out, f'policy_{task}', 'policy'),
        'train_s': train_times[task], 'eval_s': eval_s,
        'model_steps': artifact.meta['num_timesteps'],
        'final_model_return': hist[-1].get('eval/episode_reward') if hist
        else None,
        'eval': json_summary(res)}
    print(f'[4/4] {task} in MJX: return '
          f'{res["policy"]["return_mean"]:.3g} (random '
          f'{res["random"]["return_mean"]:.3g}, model predicted '
          f'{res["model"]["return_mean"]:.3g}), distance '
          f'{res["policy"]["distance_mean"]:.3g} m, max z '
          f'{res["policy"]["height_max"]:.3g} m; episodes '
          f'{res["policy"]["length_mean"]:.0f} steps (model '
          f'{res["model"]["length_mean"]:.0f}); model error on the real '
          f'path at 10 steps {_fmt(res["replay"]["mse"].get("10"))} '
          f'({eval_s:.0f} s)')

  # Plots.
  dt = ModelEnv(model, args.robot, args.tasks[0]).dt
  figs = {'learning_curve': plots.plot_learning_curves(
      histories, os.path.join(out, 'learning_curve.png')),
          'paths': plots.plot_paths(
              dict(results, untrained={'arrays': {'policy': results[
                  args.tasks[0]]['arrays']['random']}}),
              os.path.join(out, 'paths.png'), labels=('policy',))}
  z_curves = {task: results[task]['arrays']['policy'] for task in args.tasks}
  z_curves['random'] = results[args.tasks[0]]['arrays']['random']
  # While the episodes run: after a fall, brax's models (which collide only
  # at the feet) sink through the floor, and that is no height to show.
  figs['z'] = plots.plot_z(z_curves, os.path.join(out, 'z.png'), dt=dt)
  summary['plots'] = figs
  summary['timings'] = timings
  with open(os.path.join(out, 'summary.json'), 'w') as f:
    json.dump(summary, f, indent=1, default=plain)
  print(f'[done] summary, checkpoints and plots in {out}')
  return 0


def _fmt(x) -> str:
  return 'n/a' if x is None else f'{x:.3g}'


