"""Session 71: the MOPO-style setting on the issue's 100,000-tuple GPU fits
with every member at its best epoch (the default) against the same fit with
every member at its last (`--fit-keep last`, which resumes the default fit's
checkpoints and trains nothing), paired by robot, fit seed and PPO seed
(same MJX starts): MJX distance, forecast gap and the paired difference.

    python benchmarks/results/transfer/h200_session71_keep/keep_pairs.py \
      benchmarks/results/transfer/h200_session71_keep/*/work/results > keep_pairs.md
"""
import glob
import json
import math
import os
import sys
from statistics import median

BEST = 'penalty_dataset_starts_1_0_ppo_episode_length_20'
LAST = BEST + '_fit_keep_last'


def runs(dirs: list[str]) -> dict[tuple, dict]:
  """(robot, fit seed, PPO seed, 'best' | 'last') -> the run's JSON."""
  out = {}
  for d in dirs:
    for f in glob.glob(os.path.join(d, 'transfer_*.json')):
      r = json.load(open(f))
      keep = {BEST: 'best', LAST: 'last'}.get(r['label'])
      if keep:
        out[(r['robot'], r['seed'], r['ppo_seed'], keep)] = r
  return out


def main(dirs: list[str]) -> None:
  rs = runs(dirs)
  keys = sorted({k[:3] for k in rs if k[3] == 'best'} &
                {k[:3] for k in rs if k[3] == 'last'})
  print('| robot | fit | members\' best epochs (of those run) | PPO seed | best: distance (m) '
        '| gap | disagreement | last: distance (m) | gap | disagreement |')
  print('|---|---:|---|---:|---:|---:|---:|---:|---:|---:|')
  by_robot: dict[str, list] = {}
  for k in keys:
    b, l = rs[k + ('best',)], rs[k + ('last',)]
    epochs = (', '.join(str(e) for e in b['fit']['best_epoch'])
              + f" (of {b['fit']['epochs_run']})")
    print(f"| {k[0]} | {k[1]} | {epochs} | {k[2]} | {b['distance']:.2f} "
          f"| {100 * b['transfer_gap']:.0f} % | {b['model_disagreement']:.3f} "
          f"| {l['distance']:.2f} | {100 * l['transfer_gap']:.0f} % "
          f"| {l['model_disagreement']:.3f} |")
    by_robot.setdefault(k[0], []).append((b, l))
  print()
  for robot, prs in by_robot.items():
    n = len(prs)
    d = [l['distance'] - b['distance'] for b, l in prs]
    mean = sum(d) / n
    se = (math.sqrt(sum((x - mean) ** 2 for x in d) / (n - 1) / n)
          if n > 1 else float('nan'))
    stat = lambda k, i: sum(p[i][k] for p in prs) / n
    within = lambda i: sum(p[i]['transfer_gap'] <= 0.10 for p in prs)
    print(f"{robot}: {n} pairs; best {stat('distance', 0):.2f} m, median gap "
          f"{100 * median(p[0]['transfer_gap'] for p in prs):.0f} %, "
          f"{within(0)} within 10 %; last {stat('distance', 1):.2f} m, "
          f"median gap {100 * median(p[1]['transfer_gap'] for p in prs):.0f} "
          f"%, {within(1)} within 10 %; last minus best {mean:+.2f} m (SE "
          f"{se:.2f}), further on {sum(x > 0 for x in d)} of {n}.")


if __name__ == '__main__':
  main(sys.argv[1:])
