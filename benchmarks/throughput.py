"""Random-rollout throughput: our MJX robots against brax's own MJX envs.

For each robot and batch size, both envs are stepped the same way: ``B``
envs in ``jax.vmap``, ``--steps`` steps in one jitted ``lax.scan``, uniform
random actions, no resets (brax's envs have none without wrappers). A third
column times our data collection itself (``zsl_jax.data.make_collect_fn``:
the same stepping plus auto-reset and recording), the rate ``zsl collect``
runs at. Compile time is reported apart; rates are the best of ``--repeats``
timed calls after one warm-up.

Our robots all step with brax's fast Newton settings
(``envs.robots.FAST_NEWTON``); brax's own planar envs keep the XML's solver.
So that the comparison with brax stays like for like, the column ``xml``
times our env with the XML's solver too (``--xml-solver``, by default the
robots whose settings differ from brax's), with the ratio ``xml / brax``.

  python benchmarks/throughput.py --out throughput.json
  python benchmarks/throughput.py --robots hopper --batch-sizes 1,64 --steps 10
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time

import jax
import jax.numpy as jnp

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax import data, envs
from zsl_jax.jsonio import write_json

BRAX_NAMES = {'hopper': 'hopper', 'halfcheetah': 'halfcheetah',
              'walker2d': 'walker2d', 'ant': 'ant', 'humanoid': 'humanoid'}
# The paper's PyBullet robots on one CPU core here (pybullet 3.2.7).
PYBULLET_SPS = {'hopper': 3.7e3, 'humanoid': 1.4e3}


def stepper(env, batch: int, steps: int):
  """Jitted fn(rng) stepping ``batch`` envs ``steps`` times from a reset."""

  @jax.jit
  def run(rng):
    state = jax.vmap(env.reset)(jax.random.split(rng, batch))

    def body(s, key):
      a = jax.random.uniform(key, (batch, env.action_size), minval=-1.0,
                             maxval=1.0)
      return jax.vmap(env.step)(s, a), ()

    state, _ = jax.lax.scan(body, state, jax.random.split(rng, steps))
    return state.obs.sum() + state.reward.sum()

  return run


def collector(env, batch: int, steps: int):
  fn = data.make_collect_fn(env, batch, steps, reset_every=10)
  state = jax.jit(jax.vmap(env.reset))(
      jax.random.split(jax.random.PRNGKey(0), batch))
  t = jnp.zeros((batch,), jnp.int32)
  noise = data.initial_action_noise(None, batch, env.action_size)
  return lambda rng: fn(state, t, rng, noise)[3]['obs'].sum()


def time_fn(fn, repeats: int) -> tuple[float, float]:
  """(compile + first run seconds, best run seconds)."""
  start = time.perf_counter()
  jax.block_until_ready(fn(jax.random.PRNGKey(0)))
  first = time.perf_counter() - start
  best = float('inf')
  for i in range(repeats):
    start = time.perf_counter()
    jax.block_until_ready(fn(jax.random.PRNGKey(i + 1)))
    best = min(best, time.perf_counter() - start)
  return first, best


def main(argv=None) -> dict:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robots', default=','.join(envs.ROBOTS))
  p.add_argument('--batch-sizes', default='4096,16384,1,256')
  p.add_argument('--steps', type=int, default=100)
  p.add_argument('--repeats', type=int, default=3)
  p.add_argument('--no-brax', action='store_true')
  p.add_argument('--collect-batch-sizes', default='4096',
                 help='batch sizes at which collection is timed too ("" for '
                 'none); each costs one more compile')
  p.add_argument('--xml-solver', default='hopper,halfcheetah,walker2d',
                 help='robots (comma separated) also timed with the XML\'s '
                 'solver settings, brax\'s for its planar envs, as the column '
                 '"xml" ("" for none)')
  p.add_argument('--xml-batch-sizes', default=None,
                 help='batch sizes of the "xml" column (default: all)')
  p.add_argument('--out', default=None, help='JSON output file')
  args = p.parse_args(argv)
  robots = [r for r in args.robots.split(',') if r]
  sizes = [int(b) for b in args.batch_sizes.split(',') if b]
  collect_sizes = {int(b) for b in args.collect_batch_sizes.split(',') if b}
  xml_robots = [r for r in args.xml_solver.split(',') if r in robots]
  xml_sizes = (set(sizes) if args.xml_batch_sizes is None else
               {int(b) for b in args.xml_batch_sizes.split(',') if b})
  from brax import envs as brax_envs

  result = {**data.where_run(), 'steps': args.steps,
            'versions': data.versions(), 'python': platform.python_version(),
            'rows': []}

  def save():
    if args.out:
      write_json(args.out, result)

  ours = {r: envs.make(r) for r in robots}
  xml = {r: envs.RobotEnv(envs.get_robot(r).replace(
      mjx_options=envs.robots.XML_SOLVER)) for r in xml_robots}
  theirs = {r: None if args.no_brax else brax_envs.get_environment(
      BRAX_NAMES[r], backend='mjx') for r in robots}
  # Batch sizes outermost, in the order given: a run cut short by a time
  # limit still has every robot at the first sizes.
  for batch in sizes:
    for robot in robots:
      row = {'robot': robot, 'batch': batch}
      variants = [('ours', lambda: stepper(ours[robot], batch, args.steps))]
      if theirs[robot] is not None:
        variants.append(
            ('brax', lambda: stepper(theirs[robot], batch, args.steps)))
      if robot in xml and batch in xml_sizes:
        variants.append(
            ('xml', lambda: stepper(xml[robot], batch, args.steps)))
      if batch in collect_sizes:
        variants.append(
            ('collect', lambda: collector(ours[robot], batch, args.steps)))
      for name, build in variants:
        first, best = time_fn(build(), args.repeats)
        row[f'{name}_sps'] = batch * args.steps / best
        row[f'{name}_compile_s'] = first - best
      if 'brax_sps' in row:
        row['ours_over_brax'] = row['ours_sps'] / row['brax_sps']
      if robot in PYBULLET_SPS:
        row['ours_over_pybullet'] = row['ours_sps'] / PYBULLET_SPS[robot]
      if 'xml_sps' in row and 'brax_sps' in row:
        row['xml_over_brax'] = row['xml_sps'] / row['brax_sps']
      result['rows'].append(row)
      save()
      print(json.dumps(row), file=sys.stderr, flush=True)

  print(f'\nrandom steps/s on {result["device"]} ({args.steps} steps per '
        'jitted scan)')
  print(f'{"robot":<12}{"batch":>7}{"ours":>12}{"brax":>12}{"ratio":>7}'
        f'{"collect":>12}{"xml":>12}{"xml/brax":>9}{"compile s":>10}')
  for r in result['rows']:
    print(f'{r["robot"]:<12}{r["batch"]:>7}{r["ours_sps"]:>12,.0f}'
          f'{r.get("brax_sps", float("nan")):>12,.0f}'
          f'{r.get("ours_over_brax", float("nan")):>7.2f}'
          f'{r.get("collect_sps", float("nan")):>12,.0f}'
          f'{r.get("xml_sps", float("nan")):>12,.0f}'
          f'{r.get("xml_over_brax", float("nan")):>9.2f}'
          f'{r["ours_compile_s"]:>10.1f}')
  return result


if __name__ == '__main__':
  main()
