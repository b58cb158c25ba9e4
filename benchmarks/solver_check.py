"""Is it the same robot? The XML's MJX solver settings against fast Newton.

Steps one robot under both settings from the same resets with the same
uniform random actions and prints, per setting, the episode lengths and the
sensor statistics (over the steps before each env's first episode end), then
the normalised squared difference of the two trajectories after 1, 10, 50
and 100 steps. CPU is enough; benchmarks/RESULTS.md has the figures.

  python benchmarks/solver_check.py --robot hopper --steps 200
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax import envs

SHOWN = ('vel_x', 'vel_z', 'pitch', 'z')


def rollout(env, num_envs: int, actions: jax.Array, seed: int):
  """obs [T, B, D] and alive [T, B] (before the env's first episode end)."""

  @jax.jit
  def run(rng):
    state = jax.vmap(env.reset)(jax.random.split(rng, num_envs))

    def body(s, a):
      s = jax.vmap(env.step)(s, a)
      return s, (s.obs, s.done)

    return jax.lax.scan(body, state, actions)[1]

  obs, done = jax.block_until_ready(run(jax.random.PRNGKey(seed)))
  obs, done = np.asarray(obs), np.asarray(done)
  return obs, np.cumsum(done, axis=0) == 0


def main(argv=None) -> dict:
  p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  p.add_argument('--robot', default='hopper', choices=sorted(envs.ROBOTS))
  p.add_argument('--steps', type=int, default=200)
  p.add_argument('--num-envs', type=int, default=32)
  p.add_argument('--seed', type=int, default=0)
  args = p.parse_args(argv)
  base = envs.get_robot(args.robot)
  settings = {'xml': envs.robots.XML_SOLVER, 'fast': envs.robots.FAST_NEWTON}
  names = envs.sensor_spec(args.robot).names
  probe = envs.RobotEnv(base)
  actions = jax.random.uniform(
      jax.random.PRNGKey(args.seed + 1),
      (args.steps, args.num_envs, probe.action_size), minval=-1, maxval=1)
  runs, report = {}, {}
  for label, options in settings.items():
    t = time.perf_counter()
    obs, alive = rollout(envs.RobotEnv(base.replace(mjx_options=options)),
                         args.num_envs, actions, args.seed)
    runs[label] = (obs, alive)
    lengths = alive.sum(0)
    stats = {n: (float(obs[..., i][alive].mean()),
                 float(obs[..., i][alive].std()))
             for i, n in enumerate(names) if n in SHOWN}
    report[label] = {'episode_mean': float(lengths.mean()),
                     'episode_range': (int(lengths.min()),
                                       int(lengths.max())),
                     'nan': bool(np.isnan(obs).any()), 'stats': stats}
    print(f'{label}: {time.perf_counter() - t:.1f} s with compile; episode '
          f'{lengths.mean():.1f} steps ({lengths.min()} to {lengths.max()})'
          + ''.join(f'; {n} {m:+.3f} ± {s:.3f}' for n, (m, s) in
                    stats.items()))
  (o1, a1), (o2, a2) = runs['xml'], runs['fast']
  both = a1 & a2
  scale = o1[both].std(0) + 1e-6
  report['difference'] = {}
  for t in (1, 10, 50, 100):
    if t <= args.steps and both[t - 1].any():
      b = both[t - 1]
      d = float(np.mean(((o1[t - 1][b] - o2[t - 1][b]) / scale) ** 2))
      report['difference'][t] = d
      print(f'normalised squared difference after {t} steps: {d:.4f} '
            f'({int(b.sum())} envs alive in both)')
  return report


if __name__ == '__main__':
  main()
