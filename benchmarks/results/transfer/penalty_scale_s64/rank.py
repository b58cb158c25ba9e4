"""Issue 7: does halfcheetah's MOPO-style forecast rank the policies it
trains? Every run (dataset starts, 20-step model episodes, the members'
mean, a penalty), deduplicated by (fit, penalty, PPO seed): the correlation
of the model's 200-step forecast with the MJX return, over all runs, and
within each (fit, penalty) group with at least 3 runs (both demeaned per
group), per K; and per (fit, penalty) group of at least 5 runs.

  cd benchmarks/results/transfer && python penalty_scale_s64/rank.py > penalty_scale_s64/rank.md
"""
import numpy as np

from mopo_runs import mopo_runs

runs = {}
for f, d in mopo_runs():
  o = d['model_env_options']
  key = ((d['fit']['train_fingerprint'], d['seed']), o['disagreement_penalty'],
         d['ppo_seed'])
  runs[key] = (d['members'], d['backend'], d['mjx_return'], d['model_predicted_return'])

per_group = {}
print('| K | device | runs | fits | r (all runs) | walking runs (MJX > 100) | r (walking) '
      '| slope (walking) | groups (≥ 3 runs) | r within groups |')
print('|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|')
for k, dev in sorted({(v[0], v[1]) for v in runs.values()}):
  sel = {key: v for key, v in runs.items() if (v[0], v[1]) == (k, dev)}
  x = np.array([v[2] for v in sel.values()]); y = np.array([v[3] for v in sel.values()])
  w = x > 100
  groups = {}
  for key, v in sel.items():
    groups.setdefault(key[:2], []).append((v[2], v[3]))
  gx, gy = [], []
  for g in groups.values():
    if len(g) >= 3:
      a = np.array(g); gx += list(a[:, 0] - a[:, 0].mean()); gy += list(a[:, 1] - a[:, 1].mean())
  ng = sum(len(g) >= 3 for g in groups.values())
  print(f'| {k} | {dev} | {len(x)} | {len({key[0] for key in sel})} | '
        f'{np.corrcoef(x, y)[0, 1]:+.2f} | {w.sum()} | {np.corrcoef(x[w], y[w])[0, 1]:+.2f} | '
        f'{np.polyfit(x[w], y[w], 1)[0]:.2f} | {ng} | {np.corrcoef(gx, gy)[0, 1]:+.2f} |')
  big = sorted((len(g), key, np.corrcoef(*np.array(g).T)[0, 1])
               for key, g in groups.items() if len(g) >= 5)
  per_group[k] = big
print()
for k, big in sorted(per_group.items()):
  for n, (fit, pen), r in big:
    print(f'K = {k}, fit {fit[0][:8]} s{fit[1]}, penalty {pen:g}: {n} runs, r {r:+.2f}')
