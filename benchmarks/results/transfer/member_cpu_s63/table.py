"""run.sh's table: per model and member choice (the members' mean's runs
from the folders run.sh names), per PPO seed the distance and the gap of the
forecast under the same member choice, and the pairs with the mean."""
import glob
import json
import os

import numpy as np

H = os.path.dirname(os.path.abspath(__file__))
T = os.path.dirname(H)
SOURCES = {
    'halfcheetah, white noise': [f'{H}/*.json', f'{T}/halfcheetah_cpu_s59_rho_fit7/white/*.json',
                                 f'{T}/halfcheetah_cpu_s63_penalty_fit7/*penalty10*.json'],
    'halfcheetah, correlated': [f'{H}/correlated/*.json', f'{T}/halfcheetah_cpu_s59_rho_fit7/*.json'],
    'ant, heading frame, fall cost 35': [f'{H}/ant_d0/*.json',
                                         f'{T}/reanchor_cpu_s62/ant_d0/*mopo_fall35_n25_heading_ppo*.json'],
}


def runs(patterns):
  out = {}
  for pat in patterns:
    for f in sorted(glob.glob(pat)):
      d = json.load(open(f))
      o = d['model_env_options']
      if (o.get('disagreement_penalty') != 10.0 or o.get('dataset_starts') != 1.0
          or d.get('fall_head') or 'reanchor' in d['label']):
        continue
      out.setdefault(o.get('member', 'mean'), {})[d['ppo_seed']] = d
  return out


print('| model | member | PPO seeds | distance (m) | mean ± std | gap | gap median | runs ≤ 10 % | further than the mean (pairs), Δ (m) |')
print('|---|---|---|---|---:|---|---:|---:|---|')
for name, pats in SOURCES.items():
  by = runs(pats)
  for member in ('mean', 'episode', 'step'):
    r = by.get(member)
    if not r:
      continue
    s = sorted(r)
    dist = np.array([r[k]['distance'] for k in s])
    gap = np.array([r[k]['transfer_gap'] for k in s])
    pair = ''
    if member != 'mean':
      both = [k for k in s if k in by['mean']]
      diff = np.array([r[k]['distance'] - by['mean'][k]['distance'] for k in both])
      pair = f'{int((diff > 0).sum())} / {len(both)}, {diff.mean():+.2f} ± {diff.std():.2f}'
    print(f'| {name} | {member} | {", ".join(map(str, s))} | '
          + ', '.join(f'{x:.2f}' for x in dist) + f' | {dist.mean():.2f} ± {dist.std():.2f} | '
          + ' / '.join(f'{100 * g:.0f}' for g in gap) + f' % | {100 * np.median(gap):.0f} % | '
          f'{int((gap <= 0.1).sum())} / {len(s)} | {pair} |')
