"""Benchmark: fitting the self-model to 100,000 random tuples of a robot.

Reports training throughput (windows per second, after the compiling first
epoch), time to the validation plateau (the best epoch) and the open-loop
error reached at 1, 10, 50 and 100 steps, next to the "state stays" and
least-squares linear baselines.

  python benchmarks/fit.py --robot ant --out runs/bench_fit.json
  python benchmarks/fit.py --all
  python benchmarks/fit.py --tiny                  # CPU smoke run
  python benchmarks/fit.py --data d.npz --tiny     # skip the collection

Measured (hopper, 100,000 random tuples: 100 rows of 1,000 steps, 1,860
episodes; default SelfModelConfig and FitConfig: hidden 256, decoder 256,
seq_len 100, batch 256, 25,600 windows an epoch, patience 10):

* one H100 (jax 0.11.2): 24,600 windows/s (2.5M open-loop steps/s), 1.04 s
  an epoch, 30 s compile and first epoch; plateau at epoch 75 (107.9 s),
  stopped at 86 (124 s). Normalised open-loop MSE at 1 / 10 / 50 / 100
  steps: model 0.0019 / 0.0094 / 0.098 / 0.58, state stays 0.048 / 0.71 /
  3.07 / 4.21, linear 0.0081 / 0.18 / 1.73 / 9.22 (few random hopper
  episodes reach 100 steps, so that column rests on few windows).
* this project's 2-core CPU: about 140 to 190 windows/s at the same sizes
  (an epoch of the default size would take about 2.5 minutes).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from typing import Any

import jax
import numpy as np

TINY = dict(steps=2000, num_envs=10, epochs=2, hidden=32, batch_size=16,
            seq_len=20, windows_per_epoch=64, patience=2)


def parse(argv=None) -> argparse.Namespace:
  from zsl_jax.selfmodel.cli import add_config_args
  p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
  p.add_argument('--robot', default='hopper')
  p.add_argument('--all', action='store_true', help='every robot')
  p.add_argument('--data', default=None,
                 help='use this dataset .npz instead of collecting')
  p.add_argument('--steps', type=int, default=100_000, help='tuples')
  p.add_argument('--num-envs', type=int, default=100)
  # zsl fit's flags (only those given override the configs' defaults);
  # here --decoder defaults to --hidden.
  add_config_args(p)
  p.add_argument('--label', default=None, help='a name for this setting')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--tiny', action='store_true',
                 help='tiny sizes for a CPU smoke run')
  p.add_argument('--out', default=None, help='JSON results file')
  p.add_argument('--verbose', action='store_true', help='a line per epoch')
  args = p.parse_args(argv)
  if args.tiny:
    for k, v in TINY.items():
      if k in ('steps', 'num_envs') or getattr(args, k) is None:
        setattr(args, k, v)
  return args


def bench_one(robot: str | None, args) -> dict[str, Any]:
  from zsl_jax import data as data_lib
  from zsl_jax.selfmodel import epoch_line, fit
  t0 = time.perf_counter()
  if args.data:
    ds = data_lib.load(args.data)
    collect_s = None
  else:
    ds = data_lib.collect(robot, args.steps, num_envs=args.num_envs,
                          seed=args.seed)
    collect_s = time.perf_counter() - t0
  train, val = ds.split(val_fraction=0.05, seed=args.seed)
  from zsl_jax.selfmodel.cli import configs_from_args
  if args.hidden and not args.decoder:
    args.decoder = str(args.hidden)
  model_config, fit_config = configs_from_args(args)
  if fit_config.seq_len > val.steps_per_env:
    raise ValueError(f'rows of {val.steps_per_env} steps are shorter than '
                     f'seq_len {fit_config.seq_len}; pass --seq-len')
  t0 = time.perf_counter()

  def log(epoch, m):
    print(epoch_line(epoch, m), flush=True)

  if args.members > 1 or args.bootstrap:
    from zsl_jax.selfmodel.ensemble import fit_ensemble
    model, history = fit_ensemble(
        train, val, model_config, fit_config, num_members=args.members,
        bootstrap=args.bootstrap, progress_fn=log if args.verbose else None)
  else:
    model, history = fit(train, val, model_config, fit_config,
                         progress_fn=log if args.verbose else None)
  fit_s = time.perf_counter() - t0
  report = model.evaluate(val, train=train)
  secs = history['seconds']
  wps = history['windows_per_s'][1:] or history['windows_per_s']
  # The plateau of an ensemble: its last member's best epoch.
  best = int(np.max(history['best_epoch']))
  return {
      'robot': ds.robot, 'tuples': ds.num_tuples,
      'train_tuples': train.num_tuples, 'val_tuples': val.num_tuples,
      'episodes': ds.num_episodes, 'collect_s': collect_s, 'fit_s': fit_s,
      'compile_and_first_epoch_s': secs[0] if secs else None,
      'epochs': len(secs), 'best_epoch': best,
      'windows_per_s': float(np.median(wps)) if wps else None,
      'tuples_per_s': (float(np.median(wps)) * fit_config.seq_len
                       if wps else None),
      'time_to_plateau_s': float(sum(secs[:best + 1])) if best >= 0 else None,
      'stop_reason': history['stop_reason'],
      'best_val': history['best_val'],
      'open_loop': {k: report[k]['mse'] for k in ('model', 'members',
                                                  'stays', 'linear')
                    if k in report},
      'members': args.members, 'bootstrap': args.bootstrap,
      'horizons': report['horizons'], 'notes': report['notes'],
      'model_config': model.config.to_dict(),
      'fit_config': fit_config.to_dict(), 'label': args.label,
      # Per-epoch curves: train vs validation L_seq tells under- from
      # over-fitting.
      'history': {k: history[k] for k in (
          'train_seq', 'val_seq', 'train_single', 'val_single', 'seconds')},
  }


def table(results) -> str:
  lines = []
  for r in results:
    lines.append(
        f'{r["robot"]}: {r["tuples"]} tuples, {r["epochs"]} epochs, '
        f'{r["windows_per_s"]:.0f} windows/s, plateau (best epoch '
        f'{r["best_epoch"]}) after {r["time_to_plateau_s"]:.1f} s; '
        f'{r["stop_reason"]}')
    cols = [k for k in ('model', 'members', 'stays', 'linear')
            if k in r['open_loop']]
    lines.append('  horizon' + ''.join(f'{k:>12}' for k in cols))
    for h in r['horizons']:
      vals = [r['open_loop'][k][str(h)] for k in cols]
      lines.append(f'  {h:>7}' + ''.join(
          f'{v:>12.4g}' if v is not None else f'{"n/a":>12}' for v in vals))
  return '\n'.join(lines)


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  if args.all:
    from zsl_jax import envs
    robots = sorted(envs.ROBOTS)
  else:
    robots = [args.robot]
  if args.data:
    robots = [None]
  results = [bench_one(r, args) for r in robots]
  from zsl_jax.data import where_run
  out = {'benchmark': 'selfmodel_fit', **where_run(),
         'jax': jax.__version__, 'results': results}
  print(table(results))
  if args.out:
    folder = os.path.dirname(os.path.abspath(args.out))
    os.makedirs(folder, exist_ok=True)
    with open(args.out, 'w') as f:
      json.dump(out, f, indent=1)
    print(f'wrote {args.out}')
  return out


if __name__ == '__main__':
  main(sys.argv[1:])
