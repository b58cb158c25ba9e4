"""The transfer gap of issue 7: one self-model against an ensemble with its
uncertainty options, one configuration per command.

Every configuration of a robot trains PPO on task walk inside a model fitted
to the *same* random tuples (``--data``; collected there once if missing:
105 rows of 1,000 steps, 100,000 for training and 5,000 for validation),
evaluates the policy in MJX, and writes one JSON file with the MJX return
and distance, the return the model predicted for the same policy from the
same starts, and the transfer gap |predicted - real| / |real|:

  single          one SelfModel (the baseline of the table)
  mean            an ensemble of K (--members, default 5); the policy sees
                  the members' mean
  episode, step   one member drawn per episode / per step
  penalty         mean, reward -= --penalty (10) x disagreement (MOPO)
  threshold       mean, the episode ends where the disagreement passes the
                  --threshold-quantile (0.99) of its values along 100-step
                  open loops of the validation data (MOReL)
  dataset_starts  mean, --dataset-starts (0.5) of the episodes start from
                  training-data states

--member, --penalty, --penalty-floor(-quantile), --reward-penalty,
--threshold, --dataset-starts, --fall-margin and --fall-penalty also change
any option
(name the variant with --label; --fall-margin, a stricter fall rule in the
model only, and --fall-penalty, a cost on the model's falls, need no
ensemble). The prediction uses the
option's member choice without its penalty, threshold, margin or fall
cost (those shape training, not the model's forecast); the objective PPO reached is
recorded beside it. ``--fall-head`` fits the model a fall head
(``zsl_jax.selfmodel.fall_head``, cached beside it) that ends model
episodes with its probability, in training and in the forecast alike.

The models are fitted once per (robot, seed) and cached in --model-dir
(``single_s{seed}``, ``ensemble_k{K}_s{seed}``, with ``fit_record.json``), so
a sweep fits each once: ``--prepare`` does only that for the model of
``--option`` (the single model, or the ensemble for any other option) and
records the fit times, the open-loop errors and the disagreement scale, so
that no option's command pays for a fit. ``--ppo-seed N`` trains PPO again
on the same fitted model (and evaluates from the same starts).
``--eval-seed N`` evaluates in MJX from the starts of seed N instead of the
fit seed's, so that runs of different fit seeds meet the same starts.
``--time-fit`` times a K-member fit against one fit (seconds per epoch after
the compiling first). ``--summary DIR [DIR ...]`` builds the table from
the JSON files of those folders: one row per label, mean ± std over its
runs (every fit seed and PPO seed; runs of a label whose settings differ
stay rows apart, unless named by ``--pool-over KEY``; ``--relabel
OLD=NEW`` reads one label as another).

  python benchmarks/transfer.py --robot halfcheetah --prepare --option single --seed 0
  python benchmarks/transfer.py --robot halfcheetah --prepare --option mean --seed 0
  python benchmarks/transfer.py --robot halfcheetah --option episode --seed 0
  python benchmarks/transfer.py --robot halfcheetah --option penalty --ppo-seed 11
  python benchmarks/transfer.py --robot halfcheetah --time-fit --time-members 1,5,10
  python benchmarks/transfer.py --summary runs/transfer/results --out table.md
  python benchmarks/transfer.py --tiny --option step      # CPU smoke run
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import sys
import time
from collections import defaultdict
from typing import Any, Sequence

import jax
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.jsonio import finite, write_json
from zsl_jax.policy.cli import fall_margin

OPTIONS = ('single', 'mean', 'episode', 'step', 'penalty', 'threshold',
           'dataset_starts')
# The robots whose target asks for twice the single model's distance.
DISTANCE_TARGET = ('halfcheetah', 'ant')
GAP_TARGET = 0.10
DISAGREEMENT_QUANTILES = (0.5, 0.9, 0.95, 0.99, 1.0)
# The penalty option's coefficient, from a sweep on halfcheetah (CPU, session
# 19; RESULTS): on one K = 3 ensemble, 1 and 2 left PPO walking no better
# than the single model, 10 walked 9 to 15 m in each of its five PPO seeds,
# 5 and 20 in two of three, 40 went 3 m and 80 stood still. In units of the
# task's per-step reward per unit of normalised disagreement; other robots
# not yet swept.
PENALTY = 10.0
# CPU smoke sizes (the PPO preset, env counts and episode length of
# data_efficiency.py's TINY, so the tests share MJX compiles).
TINY = dict(tuples=2_000, rows=20, hidden=32, seq_len=10, members=3,
            episodes=4, episode_length=20, num_evals=2)


# -- data and models -----------------------------------------------------------
def load_data(args):
  """(train, val): the robot's dataset at --data, collected if missing."""
  from zsl_jax import data as data_lib
  path = args.data or os.path.join(
      args.work_dir, 'data',
      f'{args.robot}{data_tag(args)}{"_tiny" if args.tiny else ""}.npz')
  if not os.path.exists(path):
    rows, steps = (TINY['rows'], TINY['tuples'] // TINY['rows']) if \
        args.tiny else (105, 1000)
    t0 = time.perf_counter()
    ds = data_lib.collect(args.robot, rows * steps, num_envs=rows,
                          seed=args.data_seed,
                          action_correlation=args.action_correlation,
                          velocity_frame=args.velocity_frame)
    ds.save(path, force=True)
    print(f'collected {ds.num_tuples:,} tuples in '
          f'{time.perf_counter() - t0:.0f} s -> {path}', file=sys.stderr)
  ds = data_lib.load(path, robot=args.robot)
  # 1 row in 21 for validation: 105 rows -> 100 + 5 (100,000 + 5,000).
  train, val = ds.split(num_val_envs=max(1, round(ds.num_envs / 21)),
                        seed=args.data_seed)
  return path, train, val


def model_configs(args, train, val):
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig
  prior = {'prior_scale': args.prior_scale} if args.prior_scale else {}
  if args.tiny:
    return (SelfModelConfig(hidden_size=TINY['hidden'],
                            decoder_layers=(TINY['hidden'],), **prior),
            FitConfig(seq_len=getattr(args, 'fit_seq_len', None) or
                      TINY['seq_len'], batch_size=32,
                      max_epochs=args.fit_epochs or 2,
                      windows_per_epoch=256, val_windows=128,
                      val_batch_size=128, patience=2, seed=args.seed,
                      **fit_overrides(args)))
  n = getattr(args, 'fit_seq_len', None) or 100
  while n > 5 and not (len(train.window_starts(n)) and
                       len(val.window_starts(n))):
    n //= 2  # random hopper episodes rarely last 100 steps
  extra = {'max_epochs': args.fit_epochs} if args.fit_epochs else {}
  extra.update(fit_overrides(args))
  return SelfModelConfig(**prior), FitConfig(seq_len=n, seed=args.seed,
                                             **extra)


def fit_overrides(args) -> dict[str, Any]:
  """FitConfig's weight_decay, column_weights, monitor_columns, keep and
  monitor from the flags."""
  from zsl_jax.selfmodel.cli import parse_column_weights, parse_names
  out: dict[str, Any] = {}
  if getattr(args, 'weight_decay', None):
    out['weight_decay'] = args.weight_decay
  if getattr(args, 'column_weights', None):
    out['column_weights'] = parse_column_weights(args.column_weights)
  if getattr(args, 'monitor_columns', None):
    out['monitor_columns'] = parse_names(args.monitor_columns)
  if getattr(args, 'fit_keep', None):
    out['keep'] = args.fit_keep
  if getattr(args, 'fit_monitor', None):
    out['monitor'] = args.fit_monitor
  return out


def data_tag(args) -> str:
  """'' for the paper's independent random actions in world-frame
  velocities, else '_rho<RHO>' and/or '_heading'."""
  rho = np.atleast_1d(getattr(args, 'action_correlation', 0.0))
  tag = '_rho' + '-'.join(f'{v:g}' for v in rho) if rho.any() else ''
  return tag + ('_heading' if getattr(args, 'velocity_frame', 'world') ==
                'heading' else '')


def model_tag(args) -> str:
  """The data's tag, then '_prior<BETA>' for a randomized prior, '_n<N>'
  for --fit-seq-len, '_wd<W>' for weight decay, '_cw...' for column weights
  (``base=4`` -> ``_cw-base4``), '_mon...' for monitor columns, '_by<M>'
  for a --fit-monitor M other than 'seq', '_last' for --fit-keep last."""
  prior = getattr(args, 'prior_scale', None)
  tag = data_tag(args) + (f'_prior{prior:g}' if prior else '')
  if getattr(args, 'fit_seq_len', None):
    tag += f'_n{args.fit_seq_len}'
  cols = fit_overrides(args)
  if 'weight_decay' in cols:
    tag += f'_wd{cols["weight_decay"]:g}'
  if 'column_weights' in cols:
    tag += '_cw' + ''.join(f'-{n}{w:g}' for n, w in cols['column_weights'])
  if 'monitor_columns' in cols:
    tag += '_mon' + ''.join(f'-{n}' for n in cols['monitor_columns'])
  if cols.get('monitor', 'seq') != 'seq':
    tag += f'_by{cols["monitor"]}'
  if cols.get('keep', 'best') != 'best':
    tag += f'_{cols["keep"]}'
  return tag.replace(':', '')


def model_name(members: int, bootstrap: bool, seed: int, tag: str = '') -> str:
  if members <= 1 and not bootstrap:
    return f'single_s{seed}{tag}'
  return f'ensemble_k{members}{"_boot" if bootstrap else ""}_s{seed}{tag}'


def check_cached_epochs(path: str, record: dict[str, Any],
                        max_epochs: int) -> None:
  """Raises if the cached fit at ``path`` is not the one ``max_epochs`` asks.

  The epoch cap is not part of a model's folder name (a fit cut short is
  resumed to it), so a model cached under another cap would otherwise be
  reused silently. A fit that stopped on patience before ``max_epochs`` is
  the same fit under either cap.
  """
  have = record.get('fit_config', {}).get('max_epochs')
  if have is None or have == max_epochs:
    return
  ran = record.get('epochs_run')
  early = not str(record.get('stop_reason', '')).startswith('max_epochs')
  if early and ran is not None and ran <= max_epochs:
    return
  raise ValueError(
      f'{path} was fitted with at most {have} epochs (ran {ran}: '
      f'{record.get("stop_reason")}), but this run asks for {max_epochs}; '
      f'pass --fit-epochs {have}, another --model-dir, or remove the folder '
      'to fit again')


def reuse_keep_fit(path: str, fit_cfg) -> bool:
  """Seeds a ``--fit-keep last`` model's folder with the training
  checkpoints of the same fit under the default keep (its folder name less
  the '_last' tag), if there are any: ``keep`` may change on resume, so the
  fit then resumes from there and trains only the epochs it lacks, and the
  two models are one fit's. Returns whether it copied."""
  import shutil
  from zsl_jax.selfmodel.checkpoints import TRAIN_DIR
  tag = f'_{fit_cfg.keep}'
  if fit_cfg.keep == 'best' or not path.endswith(tag):
    return False
  src = os.path.join(path[:-len(tag)], TRAIN_DIR)
  dst = os.path.join(path, TRAIN_DIR)
  if not os.path.isdir(src) or os.path.exists(dst):
    return False
  shutil.copytree(src, dst)
  print(f'{path}: resumes the fit in {os.path.dirname(src)} (keep='
        f'{fit_cfg.keep!r})', file=sys.stderr)
  return True


def get_model(args, train, val, members: int) -> tuple[Any, dict[str, Any]]:
  """The cached model of (robot, seed, K), fitted (or resumed) if missing.

  Returns:
    (the model, its fit record: seconds, best validation, open-loop error,
    and for an ensemble the disagreement scale on the validation data).
  """
  from zsl_jax import selfmodel
  bootstrap = args.bootstrap and members > 1
  path = os.path.join(args.model_dir, args.robot,
                      model_name(members, bootstrap, args.seed, model_tag(args)))
  rec_path = os.path.join(path, 'fit_record.json')
  fingerprint = train.fingerprint()
  model_cfg, fit_cfg = model_configs(args, train, val)
  if os.path.isdir(os.path.join(path, 'selfmodel')) and os.path.exists(
      rec_path):
    with open(rec_path) as f:
      record = json.load(f)
    if record['train_fingerprint'] != fingerprint:
      raise ValueError(f'{path} was fitted on other data; pass another '
                       '--model-dir')
    check_cached_epochs(path, record, fit_cfg.max_epochs)
    return selfmodel.load(path), dict(record, cached=True)
  reuse_keep_fit(path, fit_cfg)
  t0 = time.perf_counter()
  if members > 1 or bootstrap:
    model, hist = selfmodel.fit_ensemble(
        train, val, model_cfg, fit_cfg, num_members=members,
        bootstrap=bootstrap, out_dir=path, progress=args.progress)
  else:
    model, hist = selfmodel.fit(train, val, model_cfg, fit_cfg, out_dir=path,
                                progress=args.progress)
  fit_s = time.perf_counter() - t0
  report = model.evaluate(val, train=train)
  record = {
      'path': path, 'members': int(members), 'bootstrap': bool(bootstrap),
      'train_fingerprint': fingerprint, 'fit_s': fit_s,
      **selfmodel.fit_outcome(hist),
      'seconds_per_epoch': _median(hist['seconds'][1:] or hist['seconds']),
      'open_loop': {k: report[k]['mse'] for k in (
          'model', 'members', 'stays', 'linear') if k in report},
      'model_config': model.config.to_dict(),
      'fit_config': fit_cfg.to_dict()}
  if members > 1:
    record['disagreement'] = selfmodel.disagreement_stats(
        model, val, horizon=fit_cfg.seq_len,
        quantiles=DISAGREEMENT_QUANTILES)
  write_json(rec_path, record)
  return model, dict(record, cached=False)


def get_fall_head(args, model, fit_record: dict[str, Any], train, val
                  ) -> tuple[Any, dict[str, Any]]:
  """The model's fall head (``--fall-head``), cached beside the model as
  ``fall_head.npz``; fitted (on the model's own training data) if missing.

  Returns:
    (the head, its fit record, with 'fit_s' and 'cached').
  """
  from zsl_jax.selfmodel.fall_head import FallHeadConfig, load_or_fit
  config = (FallHeadConfig.tiny(TINY['seq_len']) if args.tiny
            else FallHeadConfig())
  return load_or_fit(os.path.join(fit_record['path'], 'fall_head.npz'),
                     model, train, val, config)


# -- one configuration ---------------------------------------------------------
def env_options(args, fit_record: dict[str, Any], val, model
                ) -> dict[str, Any]:
  """The ModelEnv options of --option with the overrides given."""
  opts: dict[str, Any] = {}
  if args.option != 'single':
    opts['member'] = args.option if args.option in ('episode', 'step') \
        else 'mean'
  if args.option == 'penalty':
    opts['disagreement_penalty'] = PENALTY
  if args.option == 'dataset_starts':
    opts['dataset_starts'] = 0.5
  if args.member is not None:
    opts['member'] = args.member
  if args.penalty is not None:
    opts['disagreement_penalty'] = args.penalty
  if args.dataset_starts is not None:
    opts['dataset_starts'] = args.dataset_starts
  if args.halt_penalty is not None:
    opts['halt_penalty'] = args.halt_penalty
  if args.fall_margin is not None:
    opts['fall_margin'] = args.fall_margin
  if args.fall_penalty is not None:
    opts['fall_penalty'] = args.fall_penalty
  if args.reward_penalty is not None:
    opts['reward_penalty'] = args.reward_penalty
  if args.reanchor_every is not None:
    opts['reanchor_every'] = args.reanchor_every
  if args.threshold is not None:
    opts['disagreement_threshold'] = args.threshold
  elif args.option == 'threshold':
    opts['disagreement_threshold'] = disagreement_quantile(
        fit_record, val, model, args.threshold_quantile)
  if args.penalty_floor is not None:
    opts['penalty_floor'] = args.penalty_floor
  elif args.penalty_floor_quantile is not None:
    opts['penalty_floor'] = disagreement_quantile(
        fit_record, val, model, args.penalty_floor_quantile)
  return opts


def disagreement_quantile(fit_record: dict[str, Any], val, model,
                          q: float) -> float:
  """The q-quantile of the members' disagreement along open loops of the
  validation data (the fit record's, else computed now)."""
  stats = fit_record.get('disagreement', {})
  if str(q) not in stats.get('quantiles', {}):
    from zsl_jax.selfmodel import disagreement_stats
    stats = disagreement_stats(model, val,
                               horizon=fit_record['fit_config']['seq_len'],
                               quantiles=(q,))
  return float(stats['quantiles'][str(q)])


def ppo_config(args):
  from zsl_jax.policy import config as cfg
  if args.tiny:
    c = cfg.tiny(seed=args.seed, num_evals=TINY['num_evals'])
  else:
    c = cfg.ppo_config(args.robot, seed=args.seed)
  if args.steps:
    c = c.replace(num_timesteps=args.steps)
  if args.ppo_seed is not None:
    c = c.replace(seed=args.ppo_seed)
  c = c.replace(**cfg.parse_overrides(args.ppo))
  c.validate()
  return c


# The key of the reward-spread penalty's forecast among run_transfer's.
LCB = '_lcb'


def relative_gap(forecast: float | None, real: float) -> float | None:
  """|forecast - real| / |real|: the issue's transfer gap (None where
  either is missing or the real return is 0)."""
  if forecast is None or not real:
    return None
  return abs(forecast - real) / abs(real)


def penalised_forecast(options: dict[str, Any] | None,
                       model: dict[str, Any] | None) -> float | None:
  """The model's forecast less the penalty along the forecast's own path:
  return_mean - c x (mean disagreement per counted step) x (mean length),
  i.e. the mean over episodes of sum_t (r_t - c d_t), what the penalised
  objective PPO optimised gives the policy from the MJX evaluation's starts.

  With a ``penalty_floor`` f the penalty is c x (mean over counted steps of
  max(0, d_t - f)) x (mean length), from 'disagreement_excess_mean'.

  Args:
    options: the run's model env options (c: ``disagreement_penalty``).
    model: ``evaluate``'s 'model' figures of the run.

  Returns:
    The penalised forecast; None without a penalty.
  """
  c = (options or {}).get('disagreement_penalty')
  key = ('disagreement_excess_mean' if (options or {}).get('penalty_floor')
         else 'disagreement_mean')
  model = model or {}
  if not c or model.get(key) is None:
    return None
  return float(model['return_mean'] - c * model[key] * model['length_mean'])


def eval_seed(args: argparse.Namespace) -> int:
  """The MJX evaluation's key: --eval-seed, else the fit seed (what every
  run before --eval-seed used, so their records stay comparable)."""
  return int(args.seed if args.eval_seed is None else args.eval_seed)


def run_transfer(args) -> dict[str, Any]:
  """Fit (cached) -> PPO in the model env -> MJX evaluation; a JSON record."""
  from zsl_jax.policy.evaluate import evaluate, forecasts, json_summary
  from zsl_jax.policy.model_env import ModelEnv, disagreement_excess
  from zsl_jax.policy.train import train_policy
  data_path, train, val = load_data(args)
  members = 1 if args.option == 'single' else args.members
  model, fit_record = get_model(args, train, val, members)
  opts = env_options(args, fit_record, val, model)
  head, head_record = (get_fall_head(args, model, fit_record, train, val)
                       if args.fall_head else (None, None))
  # The head is part of the model's prediction (its forecast falls too),
  # not a shaping of PPO's reward: it goes to the forecasts as well.
  with_head = {'fall_head': head} if head is not None else {}
  env = ModelEnv(model, args.robot, args.task, dataset=train, **opts,
                 **with_head)
  ppo = ppo_config(args)
  t0 = time.perf_counter()
  artifact, hist = train_policy(env, ppo, progress=args.progress)
  ppo_s = time.perf_counter() - t0
  if args.save_policy:  # e.g. to collect the policy's own data with it
    artifact.save(args.save_policy)
  episodes = args.episodes or (TINY['episodes'] if args.tiny else 16)
  length = TINY['episode_length'] if args.tiny else None
  # What the model's prediction is (not a shaping of PPO's reward): the
  # member choice and, if it trained so, the restarted open loops.
  prediction = {k: v for k, v in opts.items()
                if k in ('member', 'reanchor_every')}
  t0 = time.perf_counter()
  raw = evaluate(artifact, args.robot, args.task, episodes=episodes,
                 seed=eval_seed(args), episode_length=length,
                 self_model=model,
                 model_env_options=dict(prediction, **with_head))
  res = json_summary(raw)
  if opts.get('penalty_floor'):
    # What the floored penalty charged along the forecast's own path: the
    # disagreement above the floor, per counted step.
    m = raw['arrays']['model']
    excess = np.asarray(disagreement_excess(m['disagreement'],
                                            opts['penalty_floor']))
    res['model']['disagreement_excess_mean'] = float(
        (excess * m['alive']).sum() / max(m['alive'].sum(), 1))
  eval_s = time.perf_counter() - t0
  real, pred = res['policy']['return_mean'], res['model']['return_mean']
  last = hist[-1] if hist else {}
  penalised = penalised_forecast(opts, res['model'])
  # The same policy's forecast under other member choices (an ensemble's
  # rollout is a choice too), from the same starts and keys.
  choices = {c: {'member': c, **with_head}
             for c in (args.forecasts if members > 1 else [])}
  # The same forecast as a chain of N-step open loops (ModelEnv's
  # reanchor_every): the length of open loop the model was fit and PPO
  # trained on, not the evaluation's 200 steps.
  for n in args.forecast_reanchor:
    choices[f'reanchor{n}'] = dict(prediction, reanchor_every=n, **with_head)
  if opts.get('reward_penalty'):
    # The forecast less the reward-spread penalty along its own path (the
    # penalty changes no observation, so the path is the forecast's): the
    # lower confidence bound PPO optimised, from the evaluation's starts.
    choices[LCB] = dict(prediction, reward_penalty=opts['reward_penalty'],
                        **with_head)
  by_choice = forecasts(artifact, args.robot, args.task, model, choices,
                        episodes=episodes, seed=eval_seed(args),
                        episode_length=length) if choices else {}
  lcb = by_choice.pop(LCB, {}).get('return_mean')
  forecast_records = {
      c: {'return': f['return_mean'], 'distance': f['distance_mean'],
          'length': f['length_mean'],
          'gap': relative_gap(f['return_mean'], real)}
      for c, f in by_choice.items()}
  return {
      'kind': 'transfer', 'robot': args.robot, 'task': args.task,
      'option': args.option, 'label': label_of(args),
      'velocity_frame': args.velocity_frame,
      'seed': int(args.seed), 'ppo_seed': int(ppo.seed),
      'eval_seed': eval_seed(args), 'tiny': bool(args.tiny), 'data': data_path,
      'saved_policy': args.save_policy,
      'action_correlation': np.asarray(args.action_correlation).tolist(),
      'train_tuples': int(train.num_tuples), 'members': int(members),
      'bootstrap': bool(fit_record['bootstrap']),
      'model_env_options': opts, 'prediction_options': prediction,
      # --fall-head: its fit record (held-out AUC, rates); None without.
      'fall_head': head_record,
      'fit': fit_record, 'ppo_s': ppo_s, 'eval_s': eval_s,
      'model_steps': int(last.get('step', 0)),
      'mjx_return': real, 'mjx_return_std': res['policy']['return_std'],
      'distance': res['policy']['distance_mean'],
      'distance_std': res['policy']['distance_std'],
      'random_return': res['random']['return_mean'],
      'random_distance': res['random']['distance_mean'],
      'model_predicted_return': pred,
      'model_predicted_distance': res['model']['distance_mean'],
      'transfer_gap': relative_gap(pred, real),
      'transfer_gap_signed': pred - real,
      # With a penalty: the penalised forecast and its gap (MOPO's bound
      # holds where it comes out at or below the MJX return).
      'model_penalised_return': penalised,
      'transfer_gap_penalised': relative_gap(penalised, real),
      # With --reward-penalty: the forecast less it (mean - c x spread).
      'model_lcb_return': lcb,
      'transfer_gap_lcb': relative_gap(lcb, real),
      'model_disagreement': res['model'].get('disagreement_mean'),
      'forecasts': forecast_records,
      # What PPO optimised (penalised, halted) at its last evaluation.
      'model_objective_return': finite(last.get('eval/episode_reward')),
      'model_task_return': finite(last.get('eval/episode_task_reward')),
      'eval_episodes': int(episodes), 'eval_episode_length':
          int(res['episode_length']), 'eval': res,
      'model_curve': {'steps': [int(r['step']) for r in hist],
                      'return': [finite(r.get('eval/episode_reward'))
                                 for r in hist]},
      'ppo_config': ppo.to_json()}


def run_prepare(args) -> dict[str, Any]:
  """Collect (if missing) and fit the model --option needs: the single
  model for 'single', the K-member ensemble for every other option."""
  data_path, train, val = load_data(args)
  members = 1 if args.option == 'single' else args.members
  _, record = get_model(args, train, val, members)
  return {'kind': 'prepare', 'robot': args.robot, 'seed': int(args.seed),
          'tiny': bool(args.tiny), 'data': data_path,
          'train_tuples': int(train.num_tuples),
          'val_tuples': int(val.num_tuples), 'members': members,
          'fit': record}


def run_time_fit(args) -> dict[str, Any]:
  """Seconds per epoch of one fit and of K-member fits, same data/sizes."""
  import dataclasses
  from zsl_jax.selfmodel import fit, fit_ensemble
  _, train, val = load_data(args)
  model_cfg, fit_cfg = model_configs(args, train, val)
  epochs = args.time_epochs
  # No early stop: every fit runs the same epochs.
  fit_cfg = dataclasses.replace(fit_cfg, max_epochs=epochs, patience=epochs)

  def timing(hist):
    secs = hist['seconds']
    return {'first_epoch_s': secs[0], 'epochs': len(secs),
            'seconds_per_epoch': _median(secs[1:] or secs)}

  model, hist = fit(train, val, model_cfg, fit_cfg)
  single = timing(hist)
  rows = []
  for k in args.time_members:
    t = timing(fit_ensemble(train, val, model_cfg, fit_cfg,
                            num_members=k)[1])
    ratio = t['seconds_per_epoch'] / single['seconds_per_epoch']
    rows.append(dict(t, members=k, ratio_to_one_fit=ratio,
                     ratio_to_k_fits=ratio / k))
    print(f'K={k}: {t["seconds_per_epoch"]:.3f} s/epoch, {ratio:.2f}x one '
          f'fit ({ratio / k:.2f} of {k} fits)', file=sys.stderr)
  return {'kind': 'time_fit', 'robot': args.robot, 'tiny': bool(args.tiny),
          'train_tuples': int(train.num_tuples), 'single': single,
          'ensembles': rows,
          # The fitted config: the robot's sizes and sensors, not the
          # unsized default the fit starts from.
          'model_config': model.config.to_dict(),
          'fit_config': fit_cfg.to_dict()}


# -- the table -----------------------------------------------------------------
def _mean_std(xs) -> tuple[float | None, float | None]:
  xs = [x for x in xs if x is not None and math.isfinite(x)]
  if not xs:
    return None, None
  return float(np.mean(xs)), float(np.std(xs, ddof=1)) if len(xs) > 1 else 0.0


def _fmt(m, s, pct: bool = False) -> str:
  if m is None:
    return 'n/a'
  if pct:
    return f'{100 * m:.1f} ± {100 * s:.1f} %'
  return f'{m:.4g} ± {s:.2g}'


def _fmt_paired(p: dict[str, Any] | None) -> str:
  """'9/15, +0.020 ± 0.110': runs further than their baseline twin, and the
  paired distance difference's mean ± std."""
  if not p or p.get('distance_diff') is None:
    return 'n/a'
  return (f'{p["further"]}/{p["pairs"]}, {p["distance_diff"]:+.3f} ± '
          f'{p["distance_diff_std"]:.3f}')


def _ppo_seed(record: dict[str, Any]) -> int:
  """PPO's seed of a record (older records keep it only in ppo_config)."""
  return int(record.get('ppo_seed',
                        record.get('ppo_config', {}).get('seed',
                                                         record['seed'])))


def _group_label(record: dict[str, Any]) -> str:
  """The table row of a record: its label, less an ``_ppoN`` suffix that
  names its PPO seed (the ``--ppo=seed=N --label X_ppoN`` runs made before
  --ppo-seed are runs of X like --ppo-seed's)."""
  label, suffix = record['label'], f'_ppo{_ppo_seed(record)}'
  if label.endswith(suffix) and len(label) > len(suffix):
    return label[:-len(suffix)]
  return label


def _settings(record: dict[str, Any]) -> dict[str, Any]:
  """What a run's figures depend on besides its seeds: K, the model's and
  the fit's settings, the model env's options (a calibrated threshold's or
  floor's value differs per fit, so only whether there is one), the action
  correlation and PPO's settings."""
  fit = record.get('fit') or {}
  opts = dict(record.get('model_env_options') or {})
  for k in ('disagreement_threshold', 'penalty_floor'):
    if opts.get(k) is not None:
      opts[k] = 'set'
  out = {'members': record.get('members'),
         'action_correlation': record.get('action_correlation'),
         'velocity_frame': record.get('velocity_frame', 'world')}
  out.update({f'model_env.{k}': v for k, v in opts.items()})
  out.update({f'ppo.{k}': v for k, v in
              (record.get('ppo_config') or {}).items() if k != 'seed'})
  if fit.get('model_config'):  # through from_dict: newer fields' defaults
    from zsl_jax.selfmodel import SelfModelConfig
    # (sensor names follow from the robot and the velocity frame above)
    out.update({f'model.{k}': v for k, v in SelfModelConfig.from_dict(
        fit['model_config']).to_dict().items() if k != 'sensor_names'})
  if fit.get('fit_config'):  # the same way: a run from before a field
    # (keep, session 70) has its default, and splits nothing
    from zsl_jax.selfmodel import FitConfig
    out.update({f'fit.{k}': v for k, v in FitConfig.from_dict(
        fit['fit_config']).to_dict().items() if k != 'seed'})
  return out


def _split_by_settings(label: str, runs: list, pool_over: Sequence[str] = ()
                       ) -> list[tuple[str, list]]:
  """A label's runs, split where their settings differ (a default that
  changed between runs must not average two configurations); each part's
  label names the settings that tell it apart. Settings named in
  ``pool_over`` (a full key such as ``fit.max_epochs``, or its last part,
  ``max_epochs``) do not split: runs the user chose to pool."""
  parts: dict[str, list] = {}
  pooled = set(pool_over)
  sets = [{k: v for k, v in _settings(r).items()
           if k not in pooled and k.split('.')[-1] not in pooled}
          for r in runs]
  keys = sorted({k for st in sets for k in st})
  differ = [k for k in keys if len({json.dumps(st.get(k), sort_keys=True)
                                    for st in sets}) > 1]
  for r, st in zip(runs, sets):
    name = label if not differ else label + ' [' + ', '.join(
        f'{k.split(".")[-1]}={st.get(k)}' for k in differ) + ']'
    parts.setdefault(name, []).append(r)
  return list(parts.items())


def summarize(folders: str | list[str],
              relabel: dict[str, str] | None = None,
              pool_over: Sequence[str] = ()) -> dict[str, Any]:
  """Groups the transfer JSON files of one or more folders by (robot,
  task, label); a row's mean ± std runs over every fit seed and PPO seed in
  it. Runs of one label whose settings differ become rows of their own.

  Args:
    folders: the folders of transfer JSON files.
    relabel: ``{old: new}``, labels read as others (runs of one setting
      named differently in two sessions pool; the files are not touched,
      and differing settings still split the row).
    pool_over: settings that do not split a row (see
      :func:`_split_by_settings`), e.g. ``('max_epochs',)`` to pool fits
      capped at 10 and 12 epochs; the row's label no longer names them.

  Returns:
    ``rows`` (one per row of :func:`table`; besides the means and stds,
    ``transfer_gap_median`` and ``gap_within_target``, [runs whose gap is
    at most ``GAP_TARGET``, runs with a gap]; ``paired``, the row's runs
    against the single model's of the same seeds, see :func:`_paired`)
    and ``time_fit``.
  """
  folders = [folders] if isinstance(folders, str) else list(folders)
  relabel = relabel or {}
  groups: dict[tuple, list] = defaultdict(list)
  timings = []
  paths = sorted(p for f in folders
                 for p in glob.glob(os.path.join(f, '*.json')))
  for path in paths:
    try:
      with open(path) as f:
        d = json.load(f)
    except (OSError, json.JSONDecodeError):
      continue
    if not isinstance(d, dict):
      continue
    if d.get('kind') == 'transfer':
      label = _group_label(d)
      groups[(d['robot'], d['task'], relabel.get(label, label))].append(d)
    elif d.get('kind') == 'time_fit':
      timings.append(d)
  rows, row_runs = [], []  # row_runs: each row's records, for the pairs
  split = [(robot, task, name, part)
           for (robot, task, label), runs in sorted(groups.items())
           for name, part in _split_by_settings(label, runs, pool_over)]
  for robot, task, label, runs in split:
    row = {'robot': robot, 'task': task, 'label': label,
           'option': runs[0]['option'], 'members': runs[0]['members'],
           'seeds': sorted({r['seed'] for r in runs}),  # fit seeds
           'runs': sorted([r['seed'], _ppo_seed(r)] for r in runs),
           'model_env_options': runs[0]['model_env_options']}
    for r in runs:  # the model's error along the policy's real path
      r['replay_10'] = (r.get('eval', {}).get('replay', {}).get('mse', {})
                        .get('10'))
      # The model's replay of the gait's forward velocity from the real
      # actions over MJX's own (records since session 64 keep them).
      v = r.get('eval', {}).get('replay', {}).get('forward_velocity')
      r['replay_speed'] = (v['replay_mean'] / v['real_mean']
                           if v and v['real_mean'] else None)
      # Derived here too, for the records written before they kept it.
      r['model_penalised_return'] = penalised_forecast(
          r.get('model_env_options'), (r.get('eval') or {}).get('model'))
      r['transfer_gap_penalised'] = relative_gap(
          r['model_penalised_return'], r['mjx_return'])
    for k in ('mjx_return', 'distance', 'model_predicted_return',
              'transfer_gap', 'model_disagreement', 'random_return',
              'replay_10', 'replay_speed', 'model_penalised_return',
              'transfer_gap_penalised'):
      row[k], row[k + '_std'] = _mean_std([r.get(k) for r in runs])
    gaps = [r['transfer_gap'] for r in runs
            if r.get('transfer_gap') is not None]
    # The gap's spread is heavy-tailed (a few runs at thousands of per cent):
    # the median and the count within the target say what the mean cannot.
    row['transfer_gap_median'] = float(np.median(gaps)) if gaps else None
    row['gap_within_target'] = ([sum(g <= GAP_TARGET for g in gaps), len(gaps)]
                                if gaps else None)
    penalised = [r for r in runs if r['model_penalised_return'] is not None]
    # How many runs' penalised forecast stayed at or below the MJX return.
    row['penalised_below_mjx'] = (
        [sum(r['model_penalised_return'] <= r['mjx_return']
             for r in penalised), len(penalised)] if penalised else None)
    row['forecasts'] = _forecast_gaps(runs)
    rows.append(row)
    row_runs.append(runs)
  # The baseline is the plain single model (label 'single'), not a variant
  # of it such as a shorter horizon.
  single = {(r['robot'], r['task']): (r, runs)
            for r, runs in zip(rows, row_runs)
            if r['option'] == 'single' and r['label'] == 'single'}
  for r, runs in zip(rows, row_runs):
    base, base_runs = single.get((r['robot'], r['task']), (None, None))
    r['paired'] = (_paired(runs, base_runs)
                   if base is not None and r is not base else None)
    r['distance_over_single'] = (
        _distance_ratio(runs, base_runs) if base is not None else None)
    checks = {'gap': r['transfer_gap'] is not None and
              r['transfer_gap'] <= GAP_TARGET}
    if base is not None and r is not base:
      checks['not_worse'] = (r['mjx_return'] is not None and
                             r['mjx_return'] >= base['mjx_return'])
      if r['robot'] in DISTANCE_TARGET:
        # (no ratio, so not met, where the baseline did not go forward)
        checks['distance_2x'] = (r['distance_over_single'] is not None and
                                 r['distance_over_single'] >= 2.0)
    r['targets'] = checks
  return {'rows': rows, 'time_fit': timings}


def _forecast_gaps(runs: list) -> dict[str, Any]:
  """Per member choice of ``--forecasts``: its gaps' median, mean and how
  many runs are within ``GAP_TARGET``, over the runs that have it."""
  out = {}
  for choice in sorted({c for r in runs for c in r.get('forecasts') or {}}):
    have = [r['forecasts'][choice] for r in runs
            if choice in (r.get('forecasts') or {})]
    gaps = [f['gap'] for f in have if f['gap'] is not None]
    if gaps:
      ret, ret_std = _mean_std([f['return'] for f in have])
      out[choice] = {'median': float(np.median(gaps)),
                     'mean': float(np.mean(gaps)),
                     'within': [sum(g <= GAP_TARGET for g in gaps),
                                len(gaps)],
                     'return': ret, 'return_std': ret_std}
  return out


def _distance_ratio(runs: list, base_runs: list) -> float | None:
  """A row's mean distance over the baseline's, on the runs they share.

  Over the pairs of :func:`_pair_key` where there are any (a row with more
  fits than the baseline is not divided by another set of fits), else over
  all runs of each. None where the baseline did not go forward beyond its
  own standard error: a ratio to a baseline that stood still, went
  backwards or is indistinguishable from zero says nothing (session 48:
  a single model at 0.14 ± 1.82 m gave ratios of 8 to 23).
  """
  pairs = _pairs(runs, base_runs)
  if pairs:
    runs, base_runs = [r for r, _ in pairs], [b for _, b in pairs]
  mine, _ = _mean_std([r.get('distance') for r in runs])
  ref_runs = [d for d in (b.get('distance') for b in base_runs)
              if d is not None and math.isfinite(d)]  # what _mean_std keeps
  ref, ref_std = _mean_std(ref_runs)
  if mine is None or ref is None:
    return None
  if ref <= 0 or ref <= ref_std / math.sqrt(len(ref_runs)):
    return None
  return mine / ref


def _pair_key(record: dict[str, Any]) -> tuple[int, int, int]:
  """What a run shares with its twin of another row: the fit seed, PPO's
  seed and the evaluation's starts (older records, without ``eval_seed``,
  evaluated from the fit seed's)."""
  ev = record.get('eval_seed')
  return (int(record['seed']), _ppo_seed(record),
          int(record['seed'] if ev is None else ev))


def _pairs(runs: list, base_runs: list) -> list[tuple[dict, dict]]:
  """(run, the baseline's run of the same :func:`_pair_key`) for each run
  of a row that has a twin."""
  base = {_pair_key(b): b for b in base_runs}
  return [(r, base[_pair_key(r)]) for r in runs if _pair_key(r) in base]


def _paired(runs: list, base_runs: list) -> dict[str, Any] | None:
  """A row's runs against the baseline's runs of the same fit seed, PPO
  seed and evaluation starts: how many went further and had the higher
  MJX return, and the mean ± std of the differences. Two rows' means can
  differ by less than their runs' spread; the pairs say whether one is
  ahead run by run. None where no run has a twin."""
  pairs = _pairs(runs, base_runs)
  if not pairs:
    return None
  out: dict[str, Any] = {'pairs': len(pairs)}
  for k, name in (('distance', 'further'), ('mjx_return', 'higher_return')):
    diffs = [r[k] - b[k] for r, b in pairs
             if r.get(k) is not None and b.get(k) is not None]
    out[name] = sum(d > 0 for d in diffs)
    out[k + '_diff'], out[k + '_diff_std'] = _mean_std(diffs)
  return out


def table(summary: dict[str, Any]) -> str:
  lines = [
      '| robot | option | K | runs (fits) | MJX return | distance (m) | model '
      'predicted | transfer gap | gap median (≤ 10 %) | penalised forecast '
      '(≤ MJX) | its gap | disagreement | replay error at 10 | replay speed '
      '/ MJX | distance / single | further than single, Δ distance (m) | '
      'targets |',
      '|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|'
      '---:|---:|---|']
  for r in summary['rows']:
    ratio = r['distance_over_single']
    below = r['penalised_below_mjx']
    penalised = _fmt(r['model_penalised_return'],
                     r['model_penalised_return_std'])
    if below:
      penalised += f' ({below[0]}/{below[1]})'
    penalised_gap = _fmt(r['transfer_gap_penalised'],
                         r['transfer_gap_penalised_std'], pct=True)
    targets = ', '.join(f'{k} {"yes" if v else "no"}'
                        for k, v in r['targets'].items())
    median, within = r.get('transfer_gap_median'), r.get('gap_within_target')
    median = ('n/a' if median is None else
              f'{100 * median:.1f} % ({within[0]}/{within[1]})')
    lines.append(
        f'| {r["robot"]} | {r["label"]} | {r["members"]} | '
        f'{len(r["runs"])} ({len(r["seeds"])}) | '
        f'{_fmt(r["mjx_return"], r["mjx_return_std"])} | '
        f'{_fmt(r["distance"], r["distance_std"])} | '
        f'{_fmt(r["model_predicted_return"], r["model_predicted_return_std"])}'
        f' | {_fmt(r["transfer_gap"], r["transfer_gap_std"], pct=True)} | '
        f'{median} | {penalised} | {penalised_gap} | '
        f'{_fmt(r["model_disagreement"], r["model_disagreement_std"])} | '
        f'{_fmt(r["replay_10"], r["replay_10_std"])} | '
        f'{_fmt(r["replay_speed"], r["replay_speed_std"])} | '
        f'{"n/a" if ratio is None else f"{ratio:.2f}"} | '
        f'{_fmt_paired(r.get("paired"))} | {targets} |')
  with_forecasts = [r for r in summary['rows'] if r.get('forecasts')]
  if with_forecasts:
    lines += ['', 'Forecasts under each member choice (--forecasts), from '
              'the same starts:', '',
              '| robot | option | member choice | forecast | gap median '
              '(≤ 10 %) | gap mean |', '|---|---|---|---:|---:|---:|']
    for r in with_forecasts:
      for choice, f in r['forecasts'].items():
        lines.append(
            f'| {r["robot"]} | {r["label"]} | {choice} | '
            f'{_fmt(f["return"], f["return_std"])} | '
            f'{100 * f["median"]:.1f} % '
            f'({f["within"][0]}/{f["within"][1]}) | '
            f'{100 * f["mean"]:.1f} % |')
  for t in summary['time_fit']:
    lines += ['', f'Fit time, {t["robot"]} ({t["train_tuples"]:,} tuples): '
              f'one fit {t["single"]["seconds_per_epoch"]:.3f} s/epoch', '',
              '| K | s/epoch | × one fit | share of K fits |',
              '|---:|---:|---:|---:|']
    for e in t['ensembles']:
      lines.append(f'| {e["members"]} | {e["seconds_per_epoch"]:.3f} | '
                   f'{e["ratio_to_one_fit"]:.2f} | '
                   f'{e["ratio_to_k_fits"]:.2f} |')
  return '\n'.join(lines)


# -- command line --------------------------------------------------------------

def _median(xs) -> float | None:
  return float(np.median(xs)) if len(xs) else None


def _member_list(text: str) -> list[str]:
  from zsl_jax.policy.model_env import MEMBERS
  out = [t.strip() for t in text.split(',') if t.strip()]
  bad = [t for t in out if t not in MEMBERS]
  if bad:
    raise argparse.ArgumentTypeError(
        f'unknown member choice(s) {bad}; valid: {", ".join(MEMBERS)}')
  return out


def _int_list(text: str) -> list[int]:
  try:
    out = [int(t) for t in text.split(',') if t.strip()]
  except ValueError:
    raise argparse.ArgumentTypeError(f'expected integers, got {text!r}') \
        from None
  if not out or min(out) < 1:
    raise argparse.ArgumentTypeError(f'expected positive integers: {text!r}')
  return out


def _relabel(text: str) -> tuple[str, str]:
  old, sep, new = text.partition('=')
  if not sep or not old or not new:
    raise argparse.ArgumentTypeError(f'want OLD=NEW, got {text!r}')
  return old, new


def parse(argv=None) -> argparse.Namespace:
  from zsl_jax.selfmodel.training import KEEP, MONITORS
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='halfcheetah')
  p.add_argument('--task', default='walk')
  p.add_argument('--option', choices=OPTIONS, default='single')
  p.add_argument('--label', default=None,
                 help='name of this setting in the table (default: option)')
  p.add_argument('--seed', type=int, default=0,
                 help='model fit seed, and the evaluation\'s and PPO\'s '
                 'unless --eval-seed and --ppo-seed')
  p.add_argument('--ppo-seed', type=int, default=None,
                 help='PPO\'s seed on the same fitted model and evaluation '
                 'starts; the summary counts it as another run of --label')
  p.add_argument('--eval-seed', type=int, default=None,
                 help='the MJX evaluation\'s seed (start states and the '
                 'random policy\'s actions; default --seed). The same '
                 'value across fit seeds pairs their evaluations')
  p.add_argument('--members', type=int, default=None,
                 help='ensemble size K (default 5; 3 with --tiny)')
  p.add_argument('--bootstrap', action='store_true',
                 help='bootstrap the ensemble members\' windows')
  p.add_argument('--prior-scale', type=float, default=None,
                 help='randomized prior of each model (SelfModelConfig.'
                 'prior_scale; name the variant with --label)')
  p.add_argument('--fit-seq-len', type=int, default=None,
                 help="the fit's window n (default 100, halved until the "
                 "data's episodes hold one)")
  p.add_argument('--weight-decay', type=float, default=None,
                 help="the fit's AdamW weight decay (FitConfig.weight_decay)")
  p.add_argument('--column-weights', default=None, metavar='NAME=W,...',
                 help='the fit weighs these columns so much (FitConfig.'
                 'column_weights, e.g. base=4; name the variant with '
                 '--label)')
  p.add_argument('--monitor-columns', default=None, metavar='NAME,...',
                 help="the fit's best epoch on these columns only (FitConfig."
                 'monitor_columns)')
  p.add_argument('--fit-monitor', choices=MONITORS,
                 default=None,
                 help="the validation metric that picks the fit's best epoch "
                 "and stops it (FitConfig.monitor, default 'seq')")
  p.add_argument('--fit-keep', choices=KEEP, default=None,
                 help="the fit's model: each member's best epoch on the "
                 "validation monitor (default) or the last epoch's weights "
                 '(FitConfig.keep)')
  p.add_argument('--member', choices=('mean', 'episode', 'step'),
                 default=None, help='override the option\'s member choice')
  p.add_argument('--penalty', type=float, default=None,
                 help='disagreement penalty (the penalty option: '
                 f'{PENALTY:g})')
  p.add_argument('--reward-penalty', type=float, default=None,
                 help='reward -= this x the members\' spread (std) of the '
                 'task reward (as zsl train)')
  p.add_argument('--threshold', type=float, default=None,
                 help='absolute disagreement threshold')
  p.add_argument('--fall-head', action='store_true',
                 help='end model episodes also with a fall head\'s '
                 'probability (fit on the model\'s open loops, cached as '
                 'fall_head.npz beside the model); in PPO and in the '
                 'forecast')
  p.add_argument('--threshold-quantile', type=float, default=0.99,
                 help='the threshold option\'s quantile of the validation '
                 'disagreement')
  p.add_argument('--penalty-floor', type=float, default=None,
                 help='the penalty charges only the disagreement above this')
  p.add_argument('--penalty-floor-quantile', type=float, default=None,
                 help='--penalty-floor at this quantile of the validation '
                 f'disagreement (one of {DISAGREEMENT_QUANTILES} is on '
                 'record)')
  p.add_argument('--halt-penalty', type=float, default=None)
  p.add_argument('--dataset-starts', type=float, default=None,
                 help='fraction of dataset starts (the option: 0.5)')
  p.add_argument('--fall-margin', type=fall_margin, default=None,
                 metavar='HEIGHT,PITCH',
                 help='stricter fall rule in the model (as zsl train)')
  p.add_argument('--fall-penalty', type=float, default=None,
                 help='reward -= this where the model\'s robot falls (as '
                 'zsl train)')
  p.add_argument('--reanchor-every', type=int, default=None, metavar='N',
                 help='train with the model restarted from its own '
                 'prediction every N steps (ModelEnv\'s reanchor_every)')
  p.add_argument('--steps', type=int, default=None, help='PPO steps')
  p.add_argument('--fit-epochs', type=int, default=None,
                 help='cap on the fit\'s epochs (default FitConfig\'s; '
                 '--tiny\'s 2)')
  p.add_argument('--ppo', action='append', default=[], metavar='KEY=VALUE',
                 help='override a PPOConfig field, repeatable (as zsl train; '
                 'name the variant with --label)')
  p.add_argument('--episodes', type=int, default=None,
                 help='MJX evaluation episodes (default 16)')
  p.add_argument('--forecasts', type=_member_list, default=[],
                 metavar='CHOICE,...',
                 help='an ensemble\'s forecast of the policy also under '
                 'these member choices (mean, episode, step), from the MJX '
                 'evaluation\'s starts: which rollout of the ensemble '
                 'predicts MJX best (recorded as forecasts, tabled by '
                 '--summary)')
  p.add_argument('--forecast-reanchor', type=_int_list, default=[],
                 metavar='N,...',
                 help='also forecast the policy with the model restarted '
                 'from its own prediction every N steps (ModelEnv\'s '
                 'reanchor_every; recorded as forecasts reanchorN, tabled by '
                 '--summary)')
  p.add_argument('--save-policy', default=None, metavar='DIR',
                 help='also save the trained policy there (zsl eval and '
                 'zsl collect --policy load it)')
  p.add_argument('--data', default=None, help='dataset .npz (collected '
                 'there if missing; default WORK_DIR/data/ROBOT.npz)')
  p.add_argument('--data-seed', type=int, default=0)
  from zsl_jax.data_cli import correlation
  p.add_argument('--action-correlation', type=correlation, default=0.0,
                 metavar='RHO', help='collect with uniform actions correlated '
                 'over ~1 / (1 - RHO) steps (zsl collect --action-correlation)'
                 '; 0: the paper\'s independent draws')
  p.add_argument('--velocity-frame', choices=('world', 'heading'),
                 default='world',
                 help="ant, humanoid: 'heading' collects (and so fits and "
                 'trains on) velocities along and across the base\'s heading '
                 '(zsl collect --velocity-frame); its data, models and '
                 "default label carry '_heading'")
  p.add_argument('--work-dir', default='runs/transfer')
  p.add_argument('--model-dir', default=None,
                 help='fitted-model cache (default WORK_DIR/models)')
  p.add_argument('--out-dir', default=None,
                 help='JSON results (default WORK_DIR/results)')
  p.add_argument('--prepare', action='store_true',
                 help='only collect and fit the model of --option (single, '
                 'or the ensemble for any other option)')
  p.add_argument('--time-fit', action='store_true',
                 help='time K-member fits against one fit')
  p.add_argument('--time-members', type=_int_list, default=None,
                 help='K values for --time-fit (default: --members)')
  p.add_argument('--time-epochs', type=int, default=5)
  p.add_argument('--summary', default=None, nargs='+', metavar='DIR',
                 help='build the table from the JSON files of these folders')
  p.add_argument('--relabel', type=_relabel, action='append', default=[],
                 metavar='OLD=NEW', help='--summary: read label OLD as NEW '
                 '(repeatable; pools runs of one setting named differently)')
  p.add_argument('--pool-over', action='append', default=[], metavar='KEY',
                 help='--summary: a setting that does not split a row '
                 '(repeatable; e.g. max_epochs pools fits of 10 and 12 '
                 'epochs)')
  p.add_argument('--out', default=None, help='the table (markdown) here')
  p.add_argument('--json', default=None, help='the summary JSON here')
  p.add_argument('--force', action='store_true', help='redo a result file')
  p.add_argument('--progress', action='store_true')
  p.add_argument('--tiny', action='store_true', help='CPU smoke sizes')
  args = p.parse_args(argv)
  if args.members is None:
    args.members = TINY['members'] if args.tiny else 5
  if args.members < 2:
    p.error('--members must be at least 2 (the single option is K = 1)')
  args.time_members = args.time_members or [args.members]
  args.model_dir = args.model_dir or os.path.join(args.work_dir, 'models')
  args.out_dir = args.out_dir or os.path.join(args.work_dir, 'results')
  return args


def use_compilation_cache() -> None:
  """jax's persistent cache, unless the caller (e.g. the tests) set one."""
  if not jax.config.jax_compilation_cache_dir:
    from zsl_jax.policy.train import enable_compilation_cache
    enable_compilation_cache()


def result_name(args: argparse.Namespace) -> str:
  """The JSON file of a command: one per configuration, fit seed and PPO
  seed, so that a rerun skips it."""
  tiny = '_tiny' if args.tiny else ''
  if args.prepare:
    members = 1 if args.option == 'single' else args.members
    model = model_name(members, args.bootstrap, args.seed, model_tag(args))
    return f'prepare_{args.robot}_{model}{tiny}.json'
  if args.time_fit:
    return f'time_fit_{args.robot}{tiny}.json'
  ppo = '' if args.ppo_seed is None else f'_ppo{args.ppo_seed}'
  ev = '' if args.eval_seed is None else f'_eval{args.eval_seed}'
  return (f'transfer_{args.robot}_{args.task}_{label_of(args)}'
          f'{ppo}{ev}_s{args.seed}{tiny}.json')


def label_of(args: argparse.Namespace) -> str:
  """--label, else the option, with '_heading' for heading-frame data (so
  that its runs are rows of their own beside the world frame's)."""
  if args.label:
    return args.label
  return args.option + ('_heading' if args.velocity_frame == 'heading'
                        else '')


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  if args.summary:
    summary = summarize(args.summary, dict(args.relabel), args.pool_over)
    text = table(summary)
    print(text)
    if args.out:
      os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
      with open(args.out, 'w') as f:
        f.write(text + '\n')
    if args.json:
      write_json(args.json, summary)
    return summary
  use_compilation_cache()
  path = os.path.join(args.out_dir, result_name(args))
  if os.path.exists(path) and not args.force:
    print(f'{path} exists: skipped', file=sys.stderr)
    with open(path) as f:
      return dict(json.load(f), skipped=True, path=path)
  t0 = time.perf_counter()
  if args.prepare:
    result = run_prepare(args)
  elif args.time_fit:
    result = run_time_fit(args)
  else:
    result = run_transfer(args)
  from zsl_jax import data as data_lib
  result.update(total_s=time.perf_counter() - t0,
                **data_lib.where_run(), versions=data_lib.versions())
  write_json(path, result)
  result['path'] = path
  if result['kind'] == 'transfer':
    gap = result['transfer_gap']
    print(f'{args.robot}/{args.task} {result["label"]} seed {args.seed}: MJX '
          f'return {result["mjx_return"]:.4g}, distance '
          f'{result["distance"]:.3g} m, model predicted '
          f'{result["model_predicted_return"]:.4g}, gap '
          f'{"n/a" if gap is None else f"{100 * gap:.1f} %"} '
          f'({result["total_s"]:.0f} s)')
  print(f'-> {path}')
  return result


if __name__ == '__main__':
  main()
