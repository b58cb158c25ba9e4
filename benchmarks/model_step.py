"""What one self-model env step costs, against a step that costs nothing.

For a robot and each batch size ``B``: ``B`` envs in ``jax.vmap``, ``--steps``
steps in one jitted ``lax.scan`` from a reset done beforehand, actions from a
fixed random linear policy of the observation (so nothing folds away), for

* ``model``: ``ModelEnv`` of a random-weight GRU-``--hidden`` self-model with
  the package's fused ``GRUCell`` (two gate matmuls a step);
* ``model_flax``: the same weights with flax's ``nn.GRUCell`` (six);
* ``model_nonet``: the model env without its network
  (``ppo_speed.NoNetModel``): the env's own per-step work alone;
* ``model_gemm``: ``model`` with the action's projection a GEMM
  (``GRU_CELLS['fused_gemm']``, the cell before session 52);
* ``model_pallas``: ``model`` with its GRU step one Pallas kernel
  (``GRU_CELLS['pallas']``; a GPU only: elsewhere Pallas interprets it);
* ``model_f32``, ``model_tf32``, ``model_bf16``: ``model`` with the
  self-model's products at those dot presets (``ppo_speed.AtPrecision``;
  TF32 on a GPU only, so a CPU's default list leaves it out);
* ``zero``: ``ppo_speed.ZeroCostEnv``, the same sizes and next to no work.

Per env and batch size: the best of ``--repeats`` timed calls after one
warm-up, as microseconds per batched step and env steps per second, the
compile seconds, and the kernels the compiled step loop launches (the
optimized HLO's fusions, custom calls and unfused dots: on a GPU each is a
launch, and at 4,096 envs a GRU-256 step is bound by those, not by its
arithmetic). ``ppo_speed.py --envs model,model_flax,zero`` times the same
envs inside PPO.

``--wrap`` steps each env inside brax's training wrappers (``EpisodeWrapper``
and ``AutoResetWrapper``, as PPO trains it), so the auto-reset's selects
over the env's state count too; ``--hlo-dir`` writes each compiled step
loop's optimized HLO there, to read which fusions a step launches.

  python benchmarks/model_step.py --robot ant --batch-sizes 1024,4096,16384
  python benchmarks/model_step.py --robot hopper --batch-sizes 16384 --wrap \
      --hlo-dir hlo/
  python benchmarks/model_step.py --tiny   # CPU smoke
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from typing import Any, Sequence

import jax
import jax.numpy as jnp

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.jsonio import write_json

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import ppo_speed  # noqa: E402  (its stand-in model and zero-cost env)
import timing  # noqa: E402

ENVS = tuple(n for n in ppo_speed.ENV_NAMES if n != 'real')  # no MJX here
# One launch each on a GPU: fusions (Triton GEMMs are fusions too), custom
# calls (cuBLAS GEMMs) and dots XLA left unfused, counted outside the
# computations that fusions call (their bodies run inside the one launch).
# (A result's type may be a tuple with spaces: a cuBLAS call returns its
# workspace beside the product.)
_LAUNCH = re.compile(
    r'=\s*(?:\([^=]*?\)|\S+)\s+(fusion|custom-call|dot|convolution)\(')
_CALLS = re.compile(r'\bfusion\(.*?calls=(%[\w.\-]+)')
_HEADER = re.compile(r'^(?:ENTRY\s+)?(%[\w.\-]+)\s.*\{\s*$')


def runnable_envs() -> tuple[str, ...]:
  """The ``ENVS`` this backend steps, or times (``ppo_speed.GPU_ONLY_ENVS``
  need a GPU)."""
  return ppo_speed.runnable_envs(ENVS)


def make_envs(robot: str, task: str, hidden: int, seed: int,
              names: Sequence[str] | None = None) -> dict[str, Any]:
  """The envs ``names`` (default ``runnable_envs()``) for one robot, by name
  (``ppo_speed``'s, built)."""
  from zsl_jax import envs
  model = ppo_speed.stand_in_model(robot, hidden, seed)
  variants = ppo_speed.env_variants(model, robot, task,
                                    envs.make(robot, task=task))
  return {name: variants[name]() for name in (names or runnable_envs())}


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


def training_wrapped(env):
  """``env`` in brax's per-env training wrappers, as PPO steps it: episode
  limit and truncation (``EpisodeWrapper``) and auto-reset (``AutoResetWrapper``);
  the vmap stays ours."""
  from brax.envs.wrappers import training as brax_training
  return brax_training.AutoResetWrapper(brax_training.EpisodeWrapper(
      env, int(env.episode_length), action_repeat=1))


def time_env(env, batch: int, steps: int, repeats: int, seed: int,
             hlo_path: str | None = None) -> dict[str, Any]:
  """Times ``steps`` vmapped steps of ``batch`` envs.

  Args:
    hlo_path: where to write the compiled step loop's optimized HLO text.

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

  compiled, _, t = timing.time_compiled(run, state, repeats=repeats)
  hlo = compiled.as_text()
  if hlo_path:
    with open(hlo_path, 'w') as f:
      f.write(hlo)
  best = t['best_s']
  return {'us_per_step': 1e6 * best / steps, 'sps': batch * steps / best,
          'compile_s': t['compile_s'], 'launches': launches(hlo),
          'times_s': t['times_s']}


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
  p.add_argument('--envs', default=None,
                 help=f'comma list of: {", ".join(ENVS)} (default: all that '
                 'this backend runs)')
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--wrap', action='store_true',
                 help="step inside brax's EpisodeWrapper + AutoResetWrapper, "
                      'as PPO does')
  p.add_argument('--hlo-dir', default=None,
                 help="write each step loop's optimized HLO here "
                      '(ROBOT_ENV_BB.hlo.txt)')
  p.add_argument('--tiny', action='store_true',
                 help='CPU smoke sizes (hidden 32, batch 4, 5 steps)')
  p.add_argument('--out', default=None, help='JSON output file')
  args = p.parse_args(argv)
  if args.envs is None:
    args.envs = ','.join(runnable_envs())
  ppo_speed.check_env_names(p, args.envs, ENVS)
  ppo_speed.check_runnable(p, args.envs)
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    fill_defaults(p, args, dict(hidden=32, batch_sizes='4', steps=5,
                                repeats=1))
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  from zsl_jax import data as data_lib
  names = args.envs.split(',')
  envs = make_envs(args.robot, args.task, args.hidden, args.seed, names)
  if args.wrap:
    envs = {name: training_wrapped(env) for name, env in envs.items()}
  if args.hlo_dir:
    os.makedirs(args.hlo_dir, exist_ok=True)
  result: dict[str, Any] = {
      'robot': args.robot, 'task': args.task, 'hidden': args.hidden,
      'steps': args.steps, 'repeats': args.repeats, 'tiny': bool(args.tiny),
      'wrapped': bool(args.wrap),
      **data_lib.where_run(), 'versions': data_lib.versions(), 'rows': []}
  for b in [int(x) for x in args.batch_sizes.split(',') if x]:
    row: dict[str, Any] = {'batch': b}
    for name in names:
      hlo_path = (os.path.join(args.hlo_dir,
                               f'{args.robot}_{name}_B{b}.hlo.txt')
                  if args.hlo_dir else None)
      row[name] = time_env(envs[name], b, args.steps, args.repeats, args.seed,
                           hlo_path)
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
        f'{args.repeats}{", in the training wrappers" if args.wrap else ""})')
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
