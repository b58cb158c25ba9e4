"""``zsl fit``: fit a self-model to a collected dataset.

  zsl fit --data data/ant.npz --out runs/ant/model [--epochs N ...]

  zsl fit --data data/ant.npz --out runs/ant/ensemble --members 5

Writes the checkpoints and model to ``--out`` (a fit there is resumed), the
evaluate() report beside them as ``open_loop_error.json`` and its plot as
``open_loop_error.png``. Only options given override ``FitConfig`` and
``SelfModelConfig`` defaults. ``--members K`` fits an ensemble of K in one
vmapped fit (one checkpoint); its report adds one member's error beside the
mean's and the members' disagreement on the validation data (the scale of
``--disagreement-threshold``).
"""

from __future__ import annotations

import json
import os
from typing import Any

from zsl_jax.data_cli import positive_int
from zsl_jax.selfmodel.training import KEEP, MONITORS

# --option -> (config, field); None defaults mean "not given".
_FIT_OPTIONS = {
    'epochs': 'max_epochs', 'batch_size': 'batch_size', 'seq_len': 'seq_len',
    'seed': 'seed', 'lr': 'learning_rate', 'patience': 'patience',
    'windows_per_epoch': 'windows_per_epoch', 'grad_clip': 'grad_clip',
    'lr_schedule': 'lr_schedule', 'weight_decay': 'weight_decay',
    'keep': 'keep', 'monitor': 'monitor',
}
_MODEL_OPTIONS = {'hidden': 'hidden_size', 'prior_scale': 'prior_scale'}


def register(subparsers) -> None:
  p = subparsers.add_parser(
      'fit', help='fit a self-model to random-rollout data',
      description='Fit the corrector/predictor/decoder self-model to a '
      'dataset written by `zsl collect`; resumes a fit found in --out.')
  p.add_argument('--data', required=True, help='dataset .npz')
  p.add_argument('--out', required=True, help='model/checkpoint folder')
  add_config_args(p)
  p.add_argument('--seed', type=int, default=None)
  p.add_argument('--val-fraction', type=float, default=0.05,
                 help='share of env rows held out for validation')
  p.add_argument('--no-progress', action='store_true')
  p.set_defaults(func=run)


def add_config_args(p, prefix: str = '', ensemble: bool = True) -> None:
  """The flags of SelfModelConfig, FitConfig and the ensemble (zsl fit and
  benchmarks/fit.py); a flag left out stays None: the config's default.

  Args:
    p: an argparse parser or group.
    prefix: put before every flag (``'fit-'``: ``--fit-epochs``), where the
      command has flags of its own with these names (zsl run's PPO).
    ensemble: also add ``--members`` and ``--bootstrap`` (unprefixed).
  """
  f = lambda name: f'--{prefix}{name}'
  p.add_argument(f('epochs'), type=int, default=None, help='max epochs')
  p.add_argument(f('batch-size'), type=int, default=None)
  p.add_argument(f('seq-len'), type=int, default=None,
                 help='open-loop window n of the sequence loss')
  p.add_argument(f('lr'), type=float, default=None, help='learning rate')
  p.add_argument(f('lr-schedule'), choices=('constant', 'cosine'),
                 default=None, help='learning-rate schedule over the epochs')
  p.add_argument(f('weight-decay'), type=float, default=None,
                 help='AdamW weight decay (0: Adam)')
  p.add_argument(f('patience'), type=int, default=None)
  p.add_argument(f('windows-per-epoch'), type=int, default=None)
  p.add_argument(f('grad-clip'), type=float, default=None)
  p.add_argument(f('column-weights'), type=str, default=None,
                 metavar='NAME=W,...',
                 help='weigh these state columns so much in the training '
                 'losses (others 1; scaled to mean 1), e.g. vel_x=5')
  p.add_argument(f('monitor-columns'), type=str, default=None,
                 metavar='NAME,...',
                 help='pick the best epoch on the validation loss of only '
                 'these columns (default: all)')
  p.add_argument(f('monitor'), choices=MONITORS,
                 default=None,
                 help='validation metric that picks the best epoch and stops '
                 "the fit: 'seq' the open loop (default), 'single' one step, "
                 "'recon' the corrector's, 'loss' the mean of the three (the "
                 'training objective)')
  p.add_argument(f('keep'), choices=KEEP, default=None,
                 help="the model's weights: each member's best epoch on the "
                 "validation monitor (default) or the last epoch's (where "
                 'the monitor is flat, best can keep a member at epoch 0)')
  p.add_argument(f('hidden'), type=int, default=None, help='GRU width')
  p.add_argument(f('decoder'), type=str, default=None,
                 help='decoder hidden widths, comma separated (e.g. 256)')
  p.add_argument(f('target'), choices=('delta', 'state'), default=None,
                 help='decoder predicts the change of state or the state')
  p.add_argument(f('prior-scale'), type=float, default=None,
                 help='randomized prior: a fixed random decoder, times this, '
                 'added to each model\'s (ensemble members disagree off the '
                 'data; default 0: none)')
  if ensemble:
    add_ensemble_args(p)


def add_ensemble_args(p) -> None:
  """--members K and --bootstrap (zsl fit and zsl run)."""
  p.add_argument('--members', type=positive_int, default=1,
                 help='fit an ensemble of this many self-models together '
                 '(default 1: one model)')
  p.add_argument('--bootstrap', action='store_true',
                 help='each ensemble member fits its own resample (with '
                 'replacement) of the training rows (whole trajectories)')


def config_overrides(args, prefix: str = ''
                     ) -> tuple[dict[str, Any], dict[str, Any]]:
  """(SelfModelConfig, FitConfig) fields the user set with the flags of
  ``add_config_args(p, prefix)``; the rest are left out."""
  pre = prefix.replace('-', '_')
  get = lambda o: getattr(args, pre + o, None)
  fit_kw = {f: get(o) for o, f in _FIT_OPTIONS.items() if get(o) is not None}
  model_kw = {f: get(o) for o, f in _MODEL_OPTIONS.items()
              if get(o) is not None}
  if get('decoder'):
    try:
      model_kw['decoder_layers'] = tuple(
          int(w) for w in get('decoder').split(',') if w.strip())
    except ValueError:
      raise ValueError(f'--{prefix}decoder takes comma-separated widths, '
                       f'got {get("decoder")!r}') from None
  if get('target'):
    model_kw['predict_delta'] = get('target') == 'delta'
  if get('column_weights'):
    fit_kw['column_weights'] = parse_column_weights(
        get('column_weights'), f'--{prefix}column-weights')
  if get('monitor_columns'):
    fit_kw['monitor_columns'] = parse_names(get('monitor_columns'))
  return model_kw, fit_kw


def parse_names(text: str) -> tuple[str, ...]:
  """``'vel_x, z,'`` -> ``('vel_x', 'z')`` (--monitor-columns)."""
  return tuple(n.strip() for n in text.split(',') if n.strip())


def parse_column_weights(text: str, flag: str = '--column-weights'
                         ) -> tuple[tuple[str, float], ...]:
  """``'vel_x=5,vel_y=2'`` -> ``(('vel_x', 5.0), ('vel_y', 2.0))``."""
  out = []
  for part in (p.strip() for p in text.split(',')):
    if not part:
      continue
    name, eq, w = part.rpartition('=')
    try:
      out.append((name.strip(), float(w)))
    except ValueError:
      eq = ''
    if not eq or not name.strip():
      raise ValueError(f'{flag} takes NAME=WEIGHT pairs, comma separated; '
                       f'got {part!r}')
  return tuple(out)


def configs_from_args(args) -> tuple[Any, Any]:
  """(SelfModelConfig, FitConfig) with only the options given overridden."""
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig
  model_kw, fit_kw = config_overrides(args)
  return SelfModelConfig(**model_kw), FitConfig(**fit_kw)


def plot_open_loop(report: dict[str, Any], path: str, title: str = '') -> str:
  """Open-loop error vs horizon of the model and both baselines (PNG)."""
  import matplotlib
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt
  fig, ax = plt.subplots(figsize=(6, 4))
  labels = {'model': 'self-model', 'stays': 'state stays',
            'linear': 'linear (least squares)'}
  if 'members' in report:
    labels = dict(model='ensemble mean', members='one member (mean over K)',
                  stays=labels['stays'], linear=labels['linear'])
  for k, label in labels.items():
    curve = report[k]['curve']
    steps = [i + 1 for i, v in enumerate(curve) if v is not None]
    ax.plot(steps, [v for v in curve if v is not None], label=label)
  ax.set_xlabel('open-loop steps')
  ax.set_ylabel('MSE (normalised state)')
  ax.set_yscale('log')
  ax.set_title(title or f'{report["robot"]}: open-loop error')
  ax.grid(True, alpha=0.3)
  ax.legend()
  fig.tight_layout()
  fig.savefig(path, dpi=120)
  plt.close(fig)
  return path


def summary_table(report: dict[str, Any]) -> str:
  cols = ('model', 'members', 'stays', 'linear') if 'members' in report \
      else ('model', 'stays', 'linear')
  rows = ['horizon  ' + ''.join(f'{k:>12}' for k in cols)]
  for h in report['horizons']:
    vals = [report[k]['mse'][str(h)] for k in cols]
    rows.append(f'{h:>7}  ' + ''.join(
        f'{v:>12.4g}' if v is not None else f'{"n/a":>12}' for v in vals))
  return '\n'.join(rows)


def run(args) -> int:
  from zsl_jax import data as data_lib
  from zsl_jax.selfmodel import (disagreement_stats, fit, fit_ensemble,
                                fit_outcome)
  model_config, fit_config = configs_from_args(args)
  ds = data_lib.load(args.data)
  train, val = ds.split(val_fraction=args.val_fraction)
  print(f'{ds.robot}: {train.num_tuples} train tuples ({train.num_envs} '
        f'rows), {val.num_tuples} validation tuples ({val.num_envs} rows)')
  ensemble = args.members > 1 or args.bootstrap
  if ensemble:
    model, history = fit_ensemble(
        train, val, model_config, fit_config, num_members=args.members,
        bootstrap=args.bootstrap, out_dir=args.out,
        progress=not args.no_progress)
  else:
    model, history = fit(train, val, model_config, fit_config,
                         out_dir=args.out, progress=not args.no_progress)
  report = model.evaluate(val, train=train)
  report['fit'] = fit_outcome(history)
  if ensemble:
    report['fit'].update(num_members=args.members,
                         bootstrap=bool(args.bootstrap))
    report['disagreement'] = disagreement_stats(model, val,
                                                horizon=fit_config.seq_len)
  report['model_config'] = model.config.to_dict()
  report['fit_config'] = fit_config.to_dict()
  os.makedirs(args.out, exist_ok=True)
  json_path = os.path.join(args.out, 'open_loop_error.json')
  with open(json_path, 'w') as f:
    json.dump(report, f, indent=1)
  png = plot_open_loop(report, os.path.join(args.out, 'open_loop_error.png'))
  best = history['best_val']
  best = (f'{best:.4g}' if not ensemble else
          '[' + ', '.join(f'{v:.4g}' for v in best) + ']')
  if not history['epochs_run']:  # diverged in its first epoch
    kept = '; no epoch finished: the model holds its initial weights'
  elif history.get('keep', 'best') == 'best':
    kept = ''
  else:
    kept = f'; the model keeps the last epoch, {history["epochs_run"] - 1}'
  print(f'stopped: {history["stop_reason"]}; best epoch '
        f'{history["best_epoch"]} (validation {history["monitor"]} {best})'
        f'{kept}')
  print(summary_table(report))
  if ensemble:
    d = report['disagreement']
    print(f'members\' disagreement on validation windows of {d["horizon"]} '
          f'steps: mean {d["mean"]:.4g}, ' + ', '.join(
              f'q{float(q):g} {v:.4g}' for q, v in d['quantiles'].items()))
  for note in report['notes']:
    print('note:', note)
  print(f'model: {args.out}\nreport: {json_path}\nplot: {png}')
  return 0
