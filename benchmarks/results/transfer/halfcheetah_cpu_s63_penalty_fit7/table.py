"""The table of run.sh's runs and session 59's penalty-10 runs on the same fits."""
import glob
import json
import os

import numpy as np

H = os.path.dirname(os.path.abspath(__file__))
rows = {}


def col(r, seeds, key):
  return ', '.join(f'{r[k][key]:.0f}' for k in seeds)


S59 = f'{H}/../halfcheetah_cpu_s59_rho_fit7'
# PPO seeds 15 to 17 of penalty 10 on the white-noise fit ran in ../member_cpu_s63/.
M63 = f'{H}/../member_cpu_s63'
for data, files in (('white noise', glob.glob(f'{H}/*.json') + glob.glob(f'{S59}/white/*.json')
                     + glob.glob(f'{M63}/*.json')),
                    ('correlated', glob.glob(f'{H}/correlated/*.json') + glob.glob(f'{S59}/*.json'))):
  for f in sorted(files):
    d = json.load(open(f))
    if d['model_env_options'].get('member', 'mean') != 'mean':
      continue  # member_cpu_s63's other member choices
    fc = d.get('forecasts') or {}
    rows.setdefault((data, d['model_env_options']['disagreement_penalty']), {})[
        d['ppo_seed']] = d | {'episode_gap': fc.get('episode', {}).get('gap')}
print('| data | penalty | PPO seeds | distance (m) | mean ± std | MJX return | forecast '
      '| gap | gap median | forecast < MJX | one member per episode: gap median '
      '| disagreement |')
print('|---|---:|---|---|---:|---|---|---|---:|---:|---:|---:|')
for data, pen in sorted(rows, key=lambda k: (k[0] != 'white noise', k[1])):
  r = rows[data, pen]; s = sorted(r)
  dist = np.array([r[k]['distance'] for k in s])
  gap = np.array([r[k]['transfer_gap'] for k in s])
  ep = [r[k]['episode_gap'] for k in s if r[k]['episode_gap'] is not None]
  below = sum(r[k]['model_predicted_return'] < r[k]['mjx_return'] for k in s)
  print(f'| {data} | {pen:g} | {", ".join(map(str, s))} | '
        f'{", ".join(f"{x:.2f}" for x in dist)} | {dist.mean():.2f} ± {dist.std():.2f} | '
        f'{col(r, s, "mjx_return")} | {col(r, s, "model_predicted_return")} | '
        f'{" / ".join(f"{100 * g:.0f}" for g in gap)} % | {100 * np.median(gap):.0f} % | '
        f'{below} / {len(s)} | {100 * np.median(ep):.0f} % | '
        f'{np.mean([r[k]["model_disagreement"] for k in s]):.3f} |')
