"""Does the self-model of white-noise random data know the paths a policy takes?

The paper's random actions are independent uniform draws; a policy pushes a
joint the same way for many steps. For one robot this collects a dataset per
action process (``zsl collect --action-correlation``: 0 is the paper's,
``0.9`` uniform actions correlated over ~10 steps, ``0,0.9`` half the envs
each), fits the same self-model on each, and scores every model's open loop
on every dataset's held-out rows. The errors are normalised by one fixed
scale (the first dataset's training std), so the cells of the matrix compare.

  python benchmarks/action_correlation.py --robot hopper
  python benchmarks/action_correlation.py --robot halfcheetah --fit "0;0.9;0,0.9"
  python benchmarks/action_correlation.py --tiny                     # CPU smoke

Measured on this project's 2-core CPU (session 5): see benchmarks/RESULTS.md,
"Correlated random actions".
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.data import where_run
from zsl_jax.jsonio import write_json

# CPU smoke sizes: those of tests/test_data.py's collections (hopper, 4 envs,
# 7-step episodes), so the MJX programs come from the compilation cache.
TINY = dict(tuples=240, envs=4, val_envs=1, episode_length=7, hidden=16,
            seq_len=5, epochs=1, windows_per_epoch=64, batch_size=16)


def _spec(text: str) -> float | tuple[float, ...]:
  from zsl_jax.data_cli import correlation
  return correlation(text)


def _name(rho) -> str:
  return ','.join(f'{v:g}' for v in np.atleast_1d(rho))


def collect_split(args, rho):
  from zsl_jax import data as data_lib
  kw = {'episode_length': args.episode_length} if args.episode_length else {}
  t0 = time.perf_counter()
  ds = data_lib.collect(args.robot, args.tuples, num_envs=args.envs,
                        seed=args.seed, action_correlation=rho, **kw)
  train, val = ds.split(num_val_envs=args.val_envs, seed=args.seed)
  info = {'collect_s': time.perf_counter() - t0, 'episodes': ds.num_episodes,
          'falls': int(ds.terminated.sum()), 'tuples': ds.num_tuples}
  return train, val, info


def open_loop(model, val, n: int, scale: np.ndarray, horizons) -> dict:
  """Normalised MSE at each horizon over all of val's n-step windows."""
  starts = val.window_starts(n)
  if not len(starts):
    return {'windows': 0, 'mse': {str(h): None for h in horizons}}
  s0, acts, target = (np.asarray(x) for x in val.windows(starts, n))
  pred = np.asarray(jax.jit(model.imagine)(jnp.asarray(s0),
                                           jnp.asarray(acts)))
  err = ((pred - target) / scale) ** 2  # [B, n, D]
  return {'windows': int(len(starts)),
          'mse': {str(h): float(err[:, h - 1].mean()) for h in horizons}}


def run(args) -> dict[str, Any]:
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig, fit
  specs = list(dict.fromkeys([*args.fit, *args.eval]))  # fit's first
  data = {_name(r): (r, *collect_split(args, r)) for r in specs}
  first = data[_name(specs[0])][1]
  scale = first.obs.reshape(-1, first.state_size).std(0) + 1e-3
  n = args.seq_len
  horizons = sorted({1, min(10, n), max(1, n // 2), n})
  model_cfg = SelfModelConfig(hidden_size=args.hidden,
                              decoder_layers=(args.hidden,))
  fit_cfg = FitConfig(seq_len=n, batch_size=args.batch_size,
                      max_epochs=args.epochs,
                      windows_per_epoch=args.windows_per_epoch,
                      val_windows=512, val_batch_size=256, patience=4,
                      seed=args.seed)
  fits, cells = {}, []
  fitted_cfg = model_cfg  # the fit fills in the robot's sizes and sensors
  for rho in args.fit:
    _, train, val, _ = data[_name(rho)]
    t0 = time.perf_counter()
    model, hist = fit(train, val, model_cfg, fit_cfg)
    fitted_cfg = model.config
    fits[_name(rho)] = {'fit_s': time.perf_counter() - t0,
                        'best_val': hist['best_val'],
                        'best_epoch': hist['best_epoch']}
    for other in args.eval:
      res = open_loop(model, data[_name(other)][2], n, scale, horizons)
      cells.append({'fit_on': _name(rho), 'eval_on': _name(other), **res})
      print(f'fit on {_name(rho):>7}, evaluated on {_name(other):>7}: ' +
            ', '.join(f'{h}: {v:.4g}' if v is not None else f'{h}: n/a'
                      for h, v in res['mse'].items()),
            file=sys.stderr, flush=True)
  return {'robot': args.robot, 'tiny': bool(args.tiny),
          **where_run(),
          'horizons': horizons, 'seq_len': n, 'model_config':
          fitted_cfg.to_dict(), 'fit_config': fit_cfg.to_dict(),
          'data': {k: v[3] for k, v in data.items()}, 'fits': fits,
          'cells': cells, 'scale': 'std of the first dataset\'s training '
          'states, per dimension'}


def table(result: dict[str, Any]) -> str:
  hs = result['horizons']
  lines = [f'| model fit on rho | evaluated on rho | windows | ' +
           ' | '.join(f'MSE at {h}' for h in hs) + ' |',
           '|---|---|---:|' + '---:|' * len(hs)]
  for c in result['cells']:
    vals = ' | '.join('n/a' if c['mse'][str(h)] is None else
                      f'{c["mse"][str(h)]:.3f}' for h in hs)
    lines.append(f'| {c["fit_on"]} | {c["eval_on"]} | {c["windows"]:,} | '
                 f'{vals} |')
  return '\n'.join(lines)


def parse(argv=None) -> argparse.Namespace:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='hopper')
  p.add_argument('--fit', default='0;0.9', help='action correlations to fit '
                 'on, ";"-separated; each a rho or a comma list (0,0.9)')
  p.add_argument('--eval', default='0;0.9',
                 help='action correlations to evaluate on')
  p.add_argument('--tuples', type=int, default=24_000)
  p.add_argument('--envs', type=int, default=60)
  p.add_argument('--val-envs', type=int, default=10)
  p.add_argument('--episode-length', type=int, default=None)
  p.add_argument('--hidden', type=int, default=128)
  p.add_argument('--seq-len', type=int, default=32)
  p.add_argument('--epochs', type=int, default=12)
  p.add_argument('--windows-per-epoch', type=int, default=4096)
  p.add_argument('--batch-size', type=int, default=64)
  p.add_argument('--seed', type=int, default=1)
  p.add_argument('--tiny', action='store_true', help='CPU smoke sizes')
  p.add_argument('--out', default=None, help='JSON results file')
  args = p.parse_args(argv)
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    fill_defaults(p, args, TINY)
  args.fit = [_spec(x) for x in args.fit.split(';') if x]
  args.eval = [_spec(x) for x in args.eval.split(';') if x]
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  if not jax.config.jax_compilation_cache_dir:  # the tests set their own
    from zsl_jax.policy.train import enable_compilation_cache
    enable_compilation_cache()
  result = run(args)
  print(f'\n{args.robot}: open-loop normalised MSE, {args.tuples:,} tuples '
        f'per dataset, on {result["device"]}')
  print(table(result))
  if args.out:
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    write_json(args.out, result)
  return result


if __name__ == '__main__':
  main()
