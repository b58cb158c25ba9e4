"""What one GRU step costs as XLA computes it and as the Pallas kernel does,
and which tiling of the kernel is fastest.

For each input size I in ``--inputs`` (an action: hopper 3, ant 8, humanoid
17) and batch size B: a random GRU-``--hidden`` cell's weights, ``--steps``
steps of the cell in one jitted ``lax.scan`` (each step's input a function
of the hidden state, so nothing folds away), timed as the best of
``--repeats`` calls after a warm-up, for ``xla`` (``gru_step.gru_equations``,
the default cell's step) and the kernel (``gru_step.gru_kernel``) at each
tiling of ``--configs``; with each kernel's largest difference from the XLA
step after one step and after the whole scan (float rounding, amplified by
the recurrence). The model env's whole step is ``model_step.py``'s
(``--envs model,model_pallas``).

  python benchmarks/gru_step.py --inputs 3,17 --batch-sizes 4096,16384
      # each tiling compiles: about two minutes per input size on an H100
  python benchmarks/gru_step.py --tiny   # CPU smoke (Pallas' interpreter)
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from typing import Any

import jax
import jax.numpy as jnp

from zsl_jax.jsonio import write_json
from zsl_jax.selfmodel import gru_step
from zsl_jax.selfmodel.networks import ELEMENTWISE_INPUTS

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import timing  # noqa: E402  (the step benchmarks' timing loop)

DEFAULT_CONFIGS = ('128x64x32:w8:s2', '64x64x32:w4:s2', '32x64x32:w4:s2',
                   '128x64x32:w4:s2', '64x128x32:w4:s2', '64x128x32:w8:s2',
                   '128x128x32:w8:s2', '64x64x64:w4:s2', '64x64x32:w4:s3',
                   '64x32x32:w4:s2')
_CONFIG = re.compile(r'^(\d+)x(\d+)x(\d+)(?::w(\d+))?(?::s(\d+))?$')


def parse_config(text: str) -> gru_step.KernelConfig:
  """'ROWSxCOLSxK[:wWARPS][:sSTAGES]' -> KernelConfig."""
  m = _CONFIG.match(text)
  if not m:
    raise ValueError(f'kernel config {text!r} is not ROWSxCOLSxK[:wN][:sN]')
  rows, cols, k, warps, stages = m.groups()
  d = gru_step.KernelConfig()
  return gru_step.KernelConfig(int(rows), int(cols), int(k),
                               int(warps or d.num_warps),
                               int(stages or d.num_stages))


def random_weights(key: jax.Array, n_in: int, hidden: int):
  """The cell's N_WEIGHTS arrays, at GRUCell-like scales."""
  ks = jax.random.split(key, gru_step.N_WEIGHTS)
  shapes = [(n_in, hidden)] * 3 + [(hidden,)] * 3 + [(hidden, hidden)] * 3 + [
      (hidden,)]
  scale = lambda s: (1.0 / max(s[0], 1) ** 0.5) if len(s) == 2 else 0.1
  return tuple(scale(s) * jax.random.normal(k, s) for k, s in zip(ks, shapes))


def time_step(step_fn, h0: jax.Array, n_in: int, steps: int, repeats: int
              ) -> dict[str, Any]:
  """{'us_per_step', 'compile_s', 'times_s', 'h'} of a scan of step_fn."""
  def run(h):
    def body(h, _):
      return step_fn(h, jnp.tanh(h[:, :n_in])), ()
    return jax.lax.scan(body, h, (), length=steps)[0]

  _, h, t = timing.time_compiled(run, h0, repeats=repeats)
  return {'us_per_step': 1e6 * t['best_s'] / steps,
          'compile_s': t['compile_s'], 'times_s': t['times_s'], 'h': h}


def bench(args) -> dict[str, Any]:
  from zsl_jax import data as data_lib
  configs = [(c, parse_config(c)) for c in args.configs.split(',') if c]
  result: dict[str, Any] = {
      'hidden': args.hidden, 'steps': args.steps, 'repeats': args.repeats,
      'elementwise_inputs': ELEMENTWISE_INPUTS, 'tiny': bool(args.tiny),
      'interpret': jax.default_backend() != 'gpu',
      **data_lib.where_run(), 'versions': data_lib.versions(), 'rows': []}
  for n_in in [int(x) for x in args.inputs.split(',') if x]:
    w = random_weights(jax.random.PRNGKey(args.seed), n_in, args.hidden)
    for b in [int(x) for x in args.batch_sizes.split(',') if x]:
      h0 = jnp.tanh(jax.random.normal(jax.random.PRNGKey(args.seed + 1),
                                      (b, args.hidden)))
      x0 = jnp.tanh(h0[:, :n_in])
      xla_fn = lambda h, x: gru_step.gru_equations(
          h, x, w, elementwise_inputs=ELEMENTWISE_INPUTS)
      ref = time_step(xla_fn, h0, n_in, args.steps, args.repeats)
      one_ref = jax.jit(xla_fn)(h0, x0)
      row: dict[str, Any] = {'inputs': n_in, 'batch': b,
                             'xla': {k: v for k, v in ref.items() if k != 'h'}}
      for name, cfg in configs:
        if not gru_step.kernel_tiles(args.hidden, cfg):
          continue
        fn = lambda h, x, cfg=cfg: gru_step.gru_kernel(
            h, x, w, elementwise_inputs=ELEMENTWISE_INPUTS, config=cfg)
        try:
          t = time_step(fn, h0, n_in, args.steps, args.repeats)
        except Exception as e:  # a tiling Triton cannot compile: say so
          row[name] = {'error': f'{type(e).__name__}: {str(e)[:300]}'}
          print(f'I={n_in} B={b} {name}: {row[name]["error"]}',
                file=sys.stderr, flush=True)
          continue
        one = jax.jit(fn)(h0, x0)
        row[name] = {**{k: v for k, v in t.items() if k != 'h'},
                     'max_abs_diff_1_step': float(jnp.abs(one - one_ref).max()),
                     'max_abs_diff_scan': float(
                         jnp.abs(t['h'] - ref['h']).max()),
                     'xla_over_kernel': ref['us_per_step'] / t['us_per_step']}
        print(f'I={n_in} B={b} {name}: {t["us_per_step"]:.1f} us/step '
              f'(xla {ref["us_per_step"]:.1f}), diff '
              f'{row[name]["max_abs_diff_1_step"]:.2e}', file=sys.stderr,
              flush=True)
      timed = {k: v for k, v in row.items()
               if isinstance(v, dict) and 'xla_over_kernel' in v}
      if timed:
        row['best'] = min(timed, key=lambda k: timed[k]['us_per_step'])
      result['rows'].append(row)
      if args.out:
        write_json(args.out, result)  # a run cut short keeps the rows done
  return result


def table(result: dict[str, Any]) -> str:
  lines = ['| I | batch | xla us | best kernel | its us | xla / kernel | '
           'diff 1 step | diff scan |',
           '|---|---:|---:|---|---:|---:|---:|---:|']
  for row in result['rows']:
    best = row.get('best')
    k = row.get(best, {}) if best else {}
    lines.append(
        f"| {row['inputs']} | {row['batch']} | {row['xla']['us_per_step']:.1f}"
        f" | {best or 'none'} | {k.get('us_per_step', float('nan')):.1f} | "
        f"{k.get('xla_over_kernel', float('nan')):.3f} | "
        f"{k.get('max_abs_diff_1_step', float('nan')):.1e} | "
        f"{k.get('max_abs_diff_scan', float('nan')):.1e} |")
  return '\n'.join(lines)


def parse(argv=None) -> argparse.Namespace:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--hidden', type=int, default=256)
  p.add_argument('--inputs', default='3,8,17',
                 help='input sizes (an action: hopper 3, ant 8, humanoid 17)')
  p.add_argument('--batch-sizes', default='4096,16384')
  p.add_argument('--steps', type=int, default=1000)
  p.add_argument('--repeats', type=int, default=5)
  p.add_argument('--configs', default=','.join(DEFAULT_CONFIGS),
                 help='kernel tilings, ROWSxCOLSxK[:wWARPS][:sSTAGES], comma '
                      'separated')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--tiny', action='store_true',
                 help="CPU smoke sizes (hidden 64, batch 32, 3 steps, 1 "
                      "repeat, two 16x32x16 tilings) in Pallas' interpreter")
  p.add_argument('--out', default=None, help='JSON output file')
  args = p.parse_args(argv)
  for c in args.configs.split(','):
    try:
      parse_config(c)
    except ValueError as e:
      p.error(str(e))
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    fill_defaults(p, args, dict(hidden=64, inputs='3,17', batch_sizes='32',
                                steps=3, repeats=1,
                                configs='16x32x16:w4:s2,32x32x32:w4:s2'))
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  result = bench(args)
  if args.out:
    write_json(args.out, result)
  print(table(result))
  return result


if __name__ == '__main__':
  main()
