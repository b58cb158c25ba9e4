"""What one self-model env step costs, against a step that costs nothing.

For a robot and each batch size ``B``: ``B`` envs in ``jax.vmap``, ``--steps``
steps in one jitted ``lax.scan`` from a reset done beforehand, actions from a
fixed random linear policy of the observation (so nothing folds away), for

* ``model``: ``ModelEnv`` of a random-weight GRU-``--hidden`` self-model with
  the package's fused ``GRUCell`` (two gate matmuls a step);
* ``model_flax``: the same weights with flax's ``nn.GRUCell`` (six);
* ``model_nonet``: the model env without its network
  (``ppo_speed.NoNetModel``): the env's own per-step work alone;
* ``zero``: ``ppo_speed.ZeroCostEnv``, the same sizes and next to no work.

Per env and batch size: the best of ``--repeats`` timed calls after one
warm-up, as microseconds per batched step and env steps per second, the
compile seconds, and the kernels the compiled step loop launches (the
optimized HLO's fusions, custom calls and unfused dots: on a GPU each is a
launch, and at 4,096 envs a GRU-256 step is bound by those, not by its
arithmetic). ``ppo_speed.py --envs model,model_flax,zero`` times the same
envs inside PPO.

  python benchmarks/model_step.py --robot ant --batch-sizes 1024,4096,16384
  python benchmarks/model_step.py --tiny   # CPU smoke
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from typing import Any

import jax
import jax.numpy as jnp

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.jsonio import write_json

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ppo_speed  # noqa: E402  (its stand-in model and zero-cost env)

ENVS = tuple(n for n in ppo_speed.ENV_NAMES if n != 'real')  # no MJX here
# One launch each on a GPU: fusions (Triton GEMMs are fusions too), custom
# calls (cuBLAS GEMMs) and dots XLA left unfused, counted outside the
# computations that fusions call (their bodies run inside the one launch).
_LAUNCH = re.compile(r'=\s*\S+\s+(fusion|custom-call|dot|convolution)\(')
_CALLS = re.compile(r'\bfusion\(.*?calls=(%[\w.\-]+)')
_HEADER = re.compile(r'^(?:ENTRY\s+)?(%[\w.\-]+)\s.*\{\s*$')


def make_envs(robot: str, task: str, hidden: int, seed: int
              ) -> dict[str, Any]:
  """The envs of ``ENVS`` for one robot, by name (``ppo_speed``'s, built)."""
  from zsl_jax import envs
  model = ppo_speed.stand_in_model(robot, hidden, seed)
  variants = ppo_speed.env_variants(model, robot, task,
                                    envs.make(robot, task=task))
  return {name: variants[name]() for name in ENVS}


def launches(hlo_text: str) -> int:
  """Kernel-launching instructions in an optimized HLO module's text, not
  counting those inside fusion bodies."""
  fused = set(_CALLS.findall(hlo_text))
  count, inside = 0, None
  for line in hlo_text.splitlines():
    header = _HEADER.match(line)
    if header:
      inside = header.group(1)
    elif inside not in fused and _LAUNCH.search(line):
      count += 1
  return count


def time_env(env, batch: int, steps: int, repeats: int, seed: int
             ) -> dict[str, Any]:
  """Times ``steps`` vmapped steps of ``batch`` envs.

  Returns:
    {'us_per_step', 'sps', 'compile_s', 'launches', 'times_s'}.
  """
  rng = jax.random.PRNGKey(seed)
  k_reset, k_w = jax.random.split(rng)
  state = jax.jit(jax.vmap(env.reset))(jax.random.split(k_reset, batch))
  w = 0.3 * jax.random.normal(k_w, (env.observation_size, env.action_size))

  def run(state):
    def body(s, _):
      return jax.vmap(env.step)(s, jnp.tanh(s.obs @ w)), ()
    state, _ = jax.lax.scan(body, state, (), length=steps)
    return state

  t0 = time.perf_counter()
  compiled = jax.jit(run).lower(state).compile()
  compile_s = time.perf_counter() - t0
  jax.block_until_ready(compiled(state))  # warm-up
  times = []
  for _ in range(repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(compiled(state))
    times.append(time.perf_counter() - t0)
  best = min(times)
  return {'us_per_step': 1e6 * best / steps, 'sps': batch * steps / best,
          'compile_s': compile_s, 'launches': launches(compiled.as_text()),
          'times_s': times}


def parse(argv=None) -> argparse.Namespace:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='ant')
  p.add_argument('--task', default='walk')
  p.add_argument('--hidden', type=int, default=256)
  p.add_argument('--batch-sizes', default='256,1024,4096,16384')
  p.add_argument('--steps', type=int, default=1000,
                 help='steps per timed call (one lax.scan)')
  p.add_argument('--repeats', type=int, default=5)
  p.add_argument('--envs', default=','.join(ENVS),
                 help=f'comma list of: {", ".join(ENVS)}')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--tiny', action='store_true',
                 help='CPU smoke sizes (hidden 32, batch 4, 5 steps)')
  p.add_argument('--out', default=None, help='JSON output file')
  args = p.parse_args(argv)
  ppo_speed.check_env_names(p, args.envs, ENVS)
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    fill_defaults(p, args, dict(hidden=32, batch_sizes='4', steps=5,
                                repeats=1))
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  from zsl_jax import data as data_lib
  envs = make_envs(args.robot, args.task, args.hidden, args.seed)
  names = args.envs.split(',')
  result: dict[str, Any] = {
      'robot': args.robot, 'task': args.task, 'hidden': args.hidden,
      'steps': args.steps, 'repeats': args.repeats, 'tiny': bool(args.tiny),
      **data_lib.where_run(), 'versions': data_lib.versions(), 'rows': []}
  for b in [int(x) for x in args.batch_sizes.split(',') if x]:
    row: dict[str, Any] = {'batch': b}
    for name in names:
      row[name] = time_env(envs[name], b, args.steps, args.repeats, args.seed)
      print(f'{args.robot} B={b} {name}: {row[name]["us_per_step"]:.1f} us '
            f'a step, {row[name]["launches"]} launches', file=sys.stderr,
            flush=True)
    if 'zero' in row:
      for name in names:
        if name != 'zero':
          # What a model step adds to an env step that costs nothing.
          row[f'{name}_extra_us'] = (row[name]['us_per_step']
                                     - row['zero']['us_per_step'])
    result['rows'].append(row)
    if args.out:
      write_json(args.out, result)  # a run cut short keeps the sizes done
  print(f'\n{args.robot}/{args.task} env steps on {result["device"]} '
        f'(GRU-{args.hidden}, {args.steps}-step scans, best of '
        f'{args.repeats})')
  print('| B | env | us / step | steps/s | launches | compile s |\n'
        '|---:|---|---:|---:|---:|---:|')
  for row in result['rows']:
    for name in names:
      t = row[name]
      print(f'| {row["batch"]:,} | {name} | {t["us_per_step"]:.1f} | '
            f'{t["sps"]:,.0f} | {t["launches"]} | {t["compile_s"]:.1f} |')
  return result


if __name__ == '__main__':
  main()
