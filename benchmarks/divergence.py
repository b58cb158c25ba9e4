"""How fast two nearly identical robots drift apart under the same actions.

Two modes, both from the same resets with the same uniform random actions:

* ``--mode solver``: the XML's MJX solver settings against fast Newton (is
  it the same robot?). Prints each setting's episode lengths and sensor
  statistics (over the steps before each env's first episode end).
* ``--mode perturb``: the robot against itself, the first action of one
  copy nudged by ``--eps`` (Gaussian, in action units). This is the
  predictability floor of the open loop: any model whose one-step error is
  that small still drifts off this fast, since the robot itself does.

Both print the normalised squared difference of the two sensor trajectories
(per-dimension std of the first one's states, as the self-model's errors are
scored) after 1, 10, 50 and 100 steps. CPU is enough; benchmarks/RESULTS.md
has the figures.

  python benchmarks/divergence.py --robot hopper --mode solver
  python benchmarks/divergence.py --robot halfcheetah --mode perturb --eps 1e-3
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax import envs

SHOWN = ('vel_x', 'vel_z', 'pitch', 'z')


def make_rollout(env):
  """Jitted fn(reset keys [B], actions [T, B, A]) -> obs [T, B, D], alive
  [T, B] (numpy)."""

  @jax.jit
  def run(keys, actions):
    state = jax.vmap(env.reset)(keys)

    def body(s, a):
      s = jax.vmap(env.step)(s, a)
      return s, (s.obs, s.done)

    return jax.lax.scan(body, state, actions)[1]

  def rollout(keys, actions):
    obs, done = jax.block_until_ready(run(keys, actions))
    obs, done = np.asarray(obs), np.asarray(done)
    # Alive: before the env's first episode end.
    return obs, np.cumsum(done, axis=0) == 0

  return rollout


def main(argv=None) -> dict:
  p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
  p.add_argument('--robot', default='hopper', choices=sorted(envs.ROBOTS))
  p.add_argument('--steps', type=int, default=200)
  p.add_argument('--num-envs', type=int, default=32)
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--mode', choices=('solver', 'perturb'), default='solver')
  p.add_argument('--eps', type=float, default=1e-3,
                 help='--mode perturb: std of the nudge to the first action')
  p.add_argument('--xml-solver', action='store_true',
                 help='--mode perturb: step with the XML\'s solver settings')
  p.add_argument('--copies', type=int, default=8,
                 help='--mode perturb: K nudged copies of each start for the '
                 'floor (0: none)')
  args = p.parse_args(argv)
  base = envs.get_robot(args.robot)
  names = envs.sensor_spec(args.robot).names
  probe = envs.RobotEnv(base)
  actions = jax.random.uniform(
      jax.random.PRNGKey(args.seed + 1),
      (args.steps, args.num_envs, probe.action_size), minval=-1, maxval=1)
  if args.mode == 'solver':
    first, second = 'xml', 'fast'
    runs_of = {'xml': (base.replace(mjx_options=envs.robots.XML_SOLVER),
                       actions),
               'fast': (base.replace(mjx_options=envs.robots.FAST_NEWTON),
                        actions)}
  else:
    first, second = 'robot', 'nudged'
    nudge = args.eps * jax.random.normal(jax.random.PRNGKey(args.seed + 2),
                                         actions.shape[1:])
    # Kept in range: a nudge past the clip would be no nudge at all.
    nudged = actions.at[0].set(jax.numpy.clip(actions[0] + nudge, -1, 1))
    if args.xml_solver:
      base = base.replace(mjx_options=envs.robots.XML_SOLVER)
    runs_of = {'robot': (base, actions), 'nudged': (base, nudged)}

  keys = jax.random.split(jax.random.PRNGKey(args.seed), args.num_envs)
  rollouts = {}  # one compile per robot config (and batch size)
  runs, report = {}, {'mode': args.mode}
  for label, (cfg, acts) in runs_of.items():
    t = time.perf_counter()
    if cfg not in rollouts:
      rollouts[cfg] = make_rollout(envs.RobotEnv(cfg))
    obs, alive = rollouts[cfg](keys, acts)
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
  (o1, a1), (o2, a2) = runs[first], runs[second]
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
  if args.mode == 'perturb' and args.copies > 1:
    report['floor'] = floor(rollouts[base], keys, actions, args, scale)
  return report


def floor(rollout, keys, actions, args, scale) -> dict[int, float]:
  """The open loop's error floor when the start is known to within a nudge.

  K copies of every start, each with its own nudge of the first action: the
  best any predictor can do against them is their mean, and their spread
  around it (normalised, unbiased) is that predictor's expected squared
  error. Scored at the steps where all K copies are still in their episode.
  """
  k, (t_len, b, a) = args.copies, actions.shape
  acts = jax.numpy.repeat(actions, k, axis=1)  # [T, B*K, A], copies adjacent
  nudge = args.eps * jax.random.normal(jax.random.PRNGKey(args.seed + 3),
                                       (b * k, a))
  acts = acts.at[0].set(jax.numpy.clip(acts[0] + nudge, -1, 1))
  obs, alive = rollout(jax.numpy.repeat(keys, k, axis=0), acts)
  obs = obs.reshape(t_len, b, k, -1) / scale
  alive = alive.reshape(t_len, b, k).all(-1)
  out = {}
  for t in (1, 10, 50, 100):
    if t <= t_len and alive[t - 1].any():
      o = obs[t - 1][alive[t - 1]]  # [b', K, D]
      spread = ((o - o.mean(1, keepdims=True)) ** 2).mean(-1).sum(1) / (k - 1)
      out[t] = float(spread.mean())
      print(f'floor after {t} steps (best predictor from a start known to '
            f'{args.eps:g}): {out[t]:.4f} ({int(alive[t - 1].sum())} starts)')
  return out


if __name__ == '__main__':
  main()
