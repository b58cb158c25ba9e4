"""Issue 7: the MOPO-style penalty's strength on three K = 5 H200 fits of
halfcheetah under XLA's deterministic kernels (session 64), one row per fit
and penalty, three PPO seeds each (0, 11, 12).

  cd benchmarks/results/transfer/h200_session64_penalty && python table.py > table.md
"""
import glob
import json
import os

import numpy as np

H = os.path.dirname(os.path.abspath(__file__))
rows = {}
for f in sorted(glob.glob(f'{H}/fit*/work/results/transfer_*.json')):
  d = json.load(open(f))
  o = d['model_env_options']
  rows.setdefault((d['seed'], o['disagreement_penalty']), []).append(d)

print('| fit | d50 | penalty | distance (m) | mean | MJX return | forecast | gap | gap median '
      '| runs ≤ 10 % | forecast < MJX | one member per episode: gap median | disagreement |')
print('|---:|---:|---:|---|---:|---|---|---|---:|---:|---:|---:|---:|')
pooled = {}
for (fit, pen), runs in sorted(rows.items()):
  runs.sort(key=lambda d: d['ppo_seed'])
  dist = np.array([d['distance'] for d in runs])
  gap = np.array([d['transfer_gap'] for d in runs])
  ep = np.array([d['forecasts']['episode']['gap'] for d in runs])
  below = sum(d['model_predicted_return'] < d['mjx_return'] for d in runs)
  d50 = runs[0]['fit']['disagreement']['quantiles']['0.5']
  pooled.setdefault(pen, []).append((dist, gap))
  j = lambda xs, fmt: ', '.join(fmt.format(x) for x in xs)
  print(f'| {fit} | {d50:.3f} | {pen:g} | {j(dist, "{:.1f}")} | {dist.mean():.1f} | '
        f'{j([d["mjx_return"] for d in runs], "{:.0f}")} | '
        f'{j([d["model_predicted_return"] for d in runs], "{:.0f}")} | '
        f'{" / ".join(f"{100 * g:.0f}" for g in gap)} % | {100 * np.median(gap):.0f} % | '
        f'{(gap <= 0.1).sum()} / {len(gap)} | {below} / {len(gap)} | {100 * np.median(ep):.0f} % | '
        f'{np.mean([d["model_disagreement"] for d in runs]):.3f} |')
print()
for pen, v in sorted(pooled.items()):
  dist = np.concatenate([a for a, _ in v]); gap = np.concatenate([b for _, b in v])
  print(f'penalty {pen:g}: {len(v)} fits, {len(gap)} runs, distance {dist.mean():.1f} ± '
        f'{dist.std():.1f} m, gap median {100 * np.median(gap):.0f} %, '
        f'{(gap <= 0.1).sum()} within 10 %, walks (> 5 m) {(dist > 5).sum()}')
