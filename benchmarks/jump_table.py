"""The jump's table from ``zsl run`` summaries: does the base rise?

The paper's jump test (its z figure): a policy trained inside the self-model
to jump should hold the robot's base higher, on average and at its peak,
than a random policy and than the walk policy of the same robot. For each
run folder with a ``jump`` task in its ``summary.json`` this prints one row:
the fit, the MJX and model-predicted returns, the base height (mean / max)
of the jump, random and walk policies, the episode lengths, and the verdict
on both counts. The walk policy is the run's own ``walk`` task where it has
one (``zsl run --tasks walk,jump``), else the 100,000-tuple walk run of
``benchmarks/data_efficiency.py`` with the same robot and seed (the same
random data, another fit) from ``--walk`` folders. A run with both tasks
judges its walk policy under the jump's rule too, from the jump's starts
(the jump evaluation's ``others``); the table uses that where it is there,
so all three policies' episodes end the same way (the column says which).

A jump episode ends where the base passes the robot's jump height
(``standing_height + jump_height``, the paper's rule), so a jump policy's
peak stops near that height while a walk or random policy's episode runs
on: the ``passed`` column says whether any jump episode (and any random
or walk one) passed it, which the maximum comparison alone would count
against the policy. Passing it is no jump by itself: a halfcheetah that
flips over lifts its base past it too, and its walk policies do.

  python benchmarks/jump_table.py benchmarks/results/jump \\
      --walk benchmarks/results/data_efficiency --out jump.md
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import sys
from typing import Any

from zsl_jax import envs

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import summarize  # noqa: E402  (reads the data-efficiency records)

WALK_TUPLES = 100_000


def find_summaries(paths: list[str]) -> list[str]:
  """``summary.json`` files: given directly, in a run folder, or one level
  below a folder of run folders."""
  out = []
  for p in paths:
    if os.path.isfile(p):
      out.append(p)
    elif os.path.isfile(os.path.join(p, 'summary.json')):
      out.append(os.path.join(p, 'summary.json'))
    else:
      out += sorted(glob.glob(os.path.join(p, '*', 'summary.json')))
  return out


def walk_policies(dirs: list[str]) -> dict[tuple[str, int], dict[str, Any]]:
  """(robot, seed) -> the walk policy's MJX figures of data_efficiency runs
  at ``WALK_TUPLES`` tuples (read as ``summarize.py`` reads them)."""
  models, _ = summarize.load(dirs)
  return {(rec['robot'], int(rec['seed'])): dict(rec['eval']['policy'],
                                                  source=rec['source'])
          for rec in models
          if rec.get('task', 'walk') == 'walk'
          and rec.get('tuples') == WALK_TUPLES}


def row(summary: dict[str, Any], walks: dict) -> dict[str, Any] | None:
  """One run's jump figures and verdict; None without a jump task."""
  tasks = summary.get('tasks_results', {})
  if 'jump' not in tasks:
    return None
  e = tasks['jump']['eval']
  jump, rnd, model = e['policy'], e['random'], e['model']
  robot, seed = summary['robot'], int(summary['seed'])
  if 'walk' in e.get('others', {}):
    walk, walk_source = e['others']['walk'], 'same run, jump rule'
  elif 'walk' in tasks:
    walk, walk_source = tasks['walk']['eval']['policy'], 'same run'
  else:
    walk = walks.get((robot, seed))
    walk_source = walk['source'] if walk else None
  # A count passes where the jump's base stands above every other policy's.
  others = [rnd] + ([walk] if walk else [])
  verdict = {k: all(jump[k] > o[k] for o in others)
             for k in ('height_mean', 'height_max')}
  replay = e.get('replay', {}).get('mse', {}).get('10')
  cfg = envs.get_robot(robot)
  threshold = cfg.standing_height + cfg.jump_height
  return {
      'robot': robot, 'seed': seed,
      'device': summary.get('device', summary.get('backend', '?')),
      'best_val': summary.get('model', {}).get('best_val'),
      'best_epoch': summary.get('model', {}).get('best_epoch'),
      'mjx_return': jump['return_mean'], 'random_return': rnd['return_mean'],
      'model_return': model['return_mean'],
      'distance': jump['distance_mean'],
      'z': (jump['height_mean'], jump['height_max']),
      'random_z': (rnd['height_mean'], rnd['height_max']),
      'walk_z': (walk['height_mean'], walk['height_max']) if walk else None,
      'walk_source': walk_source,
      'lengths': (jump['length_mean'], rnd['length_mean'],
                  model['length_mean']),
      'replay_10': replay, 'fit_s': summary.get('timings', {}).get('fit_s'),
      'passes_mean': verdict['height_mean'],
      'passes_max': verdict['height_max'], 'walk_compared': bool(walk),
      'threshold': threshold, 'reached': jump['height_max'] > threshold,
      'random_reached': rnd['height_max'] > threshold,
      'walk_reached': walk['height_max'] > threshold if walk else None}


def _z(pair) -> str:
  return '—' if pair is None else f'{pair[0]:.2f} / {pair[1]:.2f}'


def _num(x, fmt: str) -> str:
  return '—' if x is None else format(x, fmt)


def table(rows: list[dict[str, Any]]) -> str:
  """Markdown: one line per run, then the counts."""
  lines = [
      '| robot | seed | device | fit: best val L_seq (epoch) | MJX return '
      '| random | model predicted | distance (m) | z mean / max (m) | random '
      'z mean / max | walk z mean / max | episode: MJX / random / model '
      '(steps) | replay@10 | rises above both: mean / max | jump height '
      '(m): passed |',
      '|---|---:|---|---|---:|---:|---:|---:|---|---|---|---|---:|---|---|']
  yes = lambda ok: 'yes' if ok else 'no'
  for r in sorted(rows, key=lambda r: (r['robot'], r['seed'])):
    fit = (f'{r["best_val"]:.3f} ({r["best_epoch"]})'
           if r['best_val'] is not None else '—')
    walked = '' if r['walk_compared'] else ' (no walk run)'
    rule = ' (jump rule)' if r['walk_source'] == 'same run, jump rule' else ''
    walk_reached = ('' if r['walk_reached'] is None
                    else f', walk {yes(r["walk_reached"])}')
    lines.append(
        f'| {r["robot"]} | {r["seed"]} | {r["device"]} | {fit} | '
        f'{r["mjx_return"]:.1f} | {r["random_return"]:.1f} | '
        f'{r["model_return"]:.0f} | {r["distance"]:.2f} | {_z(r["z"])} | '
        f'{_z(r["random_z"])} | {_z(r["walk_z"])}{rule} | '
        f'{r["lengths"][0]:.0f} / {r["lengths"][1]:.0f} / '
        f'{r["lengths"][2]:.0f} | {_num(r["replay_10"], ".3f")} | '
        f'{yes(r["passes_mean"])} / {yes(r["passes_max"])}{walked} | '
        f'{r["threshold"]:.2f}: {yes(r["reached"])} (random '
        f'{yes(r["random_reached"])}{walk_reached}) |')
  n = len(rows)
  both = sum(r['passes_mean'] and r['passes_max'] for r in rows)
  peak = sum(r['passes_max'] for r in rows)
  reached = sum(r['reached'] for r in rows)
  lines += ['', f'{n} run{"" if n == 1 else "s"}: the base rises above the '
            f'other policies\' on the maximum in {peak}, on mean and maximum '
            f'in {both}; it passes the jump height in {reached} (random '
            f'actions in {sum(r["random_reached"] for r in rows)}, the walk '
            f'policy in {sum(bool(r["walk_reached"]) for r in rows)}).']
  return '\n'.join(lines)


def main(argv=None) -> dict[str, Any]:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawDescriptionHelpFormatter)
  p.add_argument('runs', nargs='+',
                 help='run folders, folders of run folders or summary.json files')
  p.add_argument('--walk', action='append', default=[],
                 help='data_efficiency.py result folders for the walk policy')
  p.add_argument('--out', default=None, help='markdown file to write')
  p.add_argument('--json', default=None, help='rows as JSON')
  args = p.parse_args(argv)
  walks = walk_policies(args.walk)
  rows = [r for f in find_summaries(args.runs)
          if (r := row(json.load(open(f)), walks)) is not None]
  if not rows:
    raise SystemExit(f'no summary.json with a jump task under {args.runs}')
  text = table(rows)
  print(text)
  if args.out:
    with open(args.out, 'w') as f:
      f.write(text + '\n')
  if args.json:
    with open(args.json, 'w') as f:
      json.dump(rows, f, indent=1)
  return {'rows': rows, 'table': text}


if __name__ == '__main__':
  main()
