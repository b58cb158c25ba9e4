"""What one self-model fit step costs with each GRU cell.

For a robot: a random-weight GRU-``--hidden`` self-model, a random batch of
``FitConfig``'s windows (``batch_size`` x ``seq_len``, or the flags), and the
jitted gradient of ``selfmodel_loss`` (the corrector, single-step and
open-loop terms, as a fit computes them) for each cell of
``networks.GRU_CELLS`` named in ``--cells``: the best of ``--repeats`` timed
calls after one warm-up, and the compile seconds. The cells compute one
function, so the ratio is what a cell's arithmetic costs a fit
(``model_step.py`` times the same cells in the model env).

  python benchmarks/fit_step.py --robot hopper
  python benchmarks/fit_step.py --tiny   # CPU smoke
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.jsonio import write_json

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ppo_speed  # noqa: E402  (its stand-in model and cell configs)
import timing  # noqa: E402


def random_batch(config, batch: int, seq_len: int, seed: int
                 ) -> dict[str, jax.Array]:
  """A normalised batch of ``losses.normalize_batch``'s layout: states0
  [B, D], actions [B, n, A], targets [B, n, D], mask [B, n]."""
  rng = np.random.default_rng(seed)
  d, a = config.state_size, config.action_size
  return {'states0': jnp.asarray(rng.normal(size=(batch, d)), jnp.float32),
          'actions': jnp.asarray(rng.uniform(-1, 1, (batch, seq_len, a)),
                                 jnp.float32),
          'targets': jnp.asarray(rng.normal(size=(batch, seq_len, d)),
                                 jnp.float32),
          'mask': jnp.ones((batch, seq_len), jnp.float32)}


def time_cell(model, cell: str, batch: dict[str, jax.Array], repeats: int
              ) -> dict[str, Any]:
  """{'ms', 'compile_s', 'times_s'} of one jitted loss gradient."""
  from zsl_jax.selfmodel import losses
  config = ppo_speed.cell_config(cell)(**dataclasses.asdict(model.config))

  def loss(params):
    return losses.selfmodel_loss(params, batch, config=config,
                                 normalizer=model.normalizer)[0]

  _, _, t = timing.time_compiled(jax.grad(loss), model.params,
                                 repeats=repeats)
  return {'ms': 1e3 * t['best_s'], 'compile_s': t['compile_s'],
          'times_s': t['times_s']}


def parse(argv=None) -> argparse.Namespace:
  from zsl_jax.selfmodel import FitConfig
  from zsl_jax.selfmodel.networks import GRU_CELLS
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='hopper')
  p.add_argument('--hidden', type=int, default=256)
  p.add_argument('--batch', type=int, default=FitConfig().batch_size)
  p.add_argument('--seq-len', type=int, default=FitConfig().seq_len)
  p.add_argument('--cells', default='fused,fused_gemm,flax',
                 help=f'comma list of: {", ".join(GRU_CELLS)}')
  p.add_argument('--repeats', type=int, default=5)
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--tiny', action='store_true',
                 help='CPU smoke sizes (hidden 16, batch 4, 5 steps)')
  p.add_argument('--out', default=None, help='JSON output file')
  args = p.parse_args(argv)
  ppo_speed.check_env_names(p, args.cells, GRU_CELLS, flag='--cells')
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    fill_defaults(p, args, dict(hidden=16, batch=4, seq_len=5, repeats=1))
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  from zsl_jax import data as data_lib
  model = ppo_speed.stand_in_model(args.robot, args.hidden, args.seed)
  batch = random_batch(model.config, args.batch, args.seq_len, args.seed)
  cells = args.cells.split(',')
  result: dict[str, Any] = {
      'robot': args.robot, 'hidden': args.hidden, 'batch': args.batch,
      'seq_len': args.seq_len, 'repeats': args.repeats,
      'tiny': bool(args.tiny), **data_lib.where_run(),
      'versions': data_lib.versions(), 'cells': {}}
  for cell in cells:
    result['cells'][cell] = time_cell(model, cell, batch, args.repeats)
    print(f'{args.robot} {cell}: {result["cells"][cell]["ms"]:.2f} ms a '
          'gradient step', file=sys.stderr, flush=True)
  base = result['cells'][cells[0]]['ms']
  for cell in cells:
    result['cells'][cell]['over_first'] = result['cells'][cell]['ms'] / base
  if args.out:
    write_json(args.out, result)
  print(f'\n{args.robot} fit gradient steps on {result["device"]} '
        f'(GRU-{args.hidden}, {args.batch} windows of {args.seq_len}, best '
        f'of {args.repeats})')
  print(f'| cell | ms / step | / {cells[0]} | compile s |\n|---|---:|---:|---:|')
  for cell in cells:
    t = result['cells'][cell]
    print(f'| {cell} | {t["ms"]:.2f} | {t["over_first"]:.3f} | '
          f'{t["compile_s"]:.1f} |')
  return result


if __name__ == '__main__':
  main()
