"""Issue 7: every GPU run of halfcheetah's MOPO-style setting (K = 5, penalty
10, 20-step model episodes from dataset states), sessions 51 to 60, pooled
per kind of data (white-noise actions; actions correlated in half the envs):
the gap per run and its sign, the MJX evaluation's standard error, the
forecast's sign against the members' disagreement, and the forecast of one
member per episode where it was recorded (session 60).

  cd benchmarks/results/transfer && python gpu_mopo_pooled_s63/pool.py > gpu_mopo_pooled_s63/pool.json
"""
import glob
import json
import math
import re

import numpy as np


def load():
  runs = []
  for f in sorted(glob.glob('h*_session*/**/transfer_halfcheetah_walk_*.json',
                            recursive=True)):
    d = json.load(open(f))
    o = d.get('model_env_options', {})
    if (o.get('disagreement_penalty') != 10.0 or o.get('dataset_starts') != 1.0
        or d['ppo_config'].get('episode_length') != 20 or d.get('tiny')):
      continue
    ep = (d.get('forecasts') or {}).get('episode', {}).get('return')
    runs.append(dict(
        src=f.split('/')[0], fit=d['fit']['train_fingerprint'],
        correlated=d['action_correlation'] not in (0, 0.0),
        mjx=d['mjx_return'], fc=d['model_predicted_return'],
        dist=d['distance'], dis=d['model_disagreement'], episode=ep,
        se=d['mjx_return_std'] / math.sqrt(d['eval_episodes'])))
  # Session 53's fits 0 and 2 (white noise): their JSONs fell to a .gitignore
  # rule (found in session 60); each log's last line keeps the figures.
  pat = re.compile(r'MJX return ([-\d.]+), distance ([-\d.]+) m, '
                   r'model predicted ([-\d.]+), gap')
  for f in sorted(glob.glob('h100_session53_mopo_fit*/*/halfcheetah_penalty_'
                            'dataset_starts_1_0_ppo_episode_length_20*.log')):
    m = pat.search(open(f).read())
    runs.append(dict(src=f.split('/')[0], fit=f.split('/')[0],
                     correlated=False, mjx=float(m[1]), dist=float(m[2]),
                     fc=float(m[3]), dis=None, episode=None, se=None))
  return runs


def pool(runs):
  rel = lambda r, x: (x - r['mjx']) / abs(r['mjx'])
  signed = np.array([rel(r, r['fc']) for r in runs])
  gap = np.abs(signed)
  dist = np.array([r['dist'] for r in runs])
  out = {'runs': len(runs), 'fits': len({r['fit'] for r in runs}),
         'distance_mean': float(dist.mean()), 'distance_std': float(dist.std()),
         'gap_median': float(np.median(gap)), 'gap_mean': float(gap.mean()),
         'within_10': int((gap <= 0.1).sum()),
         'forecast_below_mjx': int((signed < 0).sum()),
         'signed_gap_median': float(np.median(signed))}
  se = [r['se'] / abs(r['mjx']) for r in runs if r['se'] is not None]
  out['mjx_standard_error_rel_median'] = float(np.median(se))
  out['gap_over_2_standard_errors'] = int(sum(
      g > 2 * r['se'] / abs(r['mjx']) for g, r in zip(gap, runs)
      if r['se'] is not None))
  dis = np.array([r['dis'] for r in runs if r['dis'] is not None])
  sd = np.array([s for s, r in zip(signed, runs) if r['dis'] is not None])
  out['corr_disagreement_signed_gap'] = float(np.corrcoef(dis, sd)[0, 1])
  out['by_disagreement'] = {
      f'{lo}-{hi}': {'runs': int(((dis >= lo) & (dis < hi)).sum()),
                     'signed_gap_median': float(np.median(
                         sd[(dis >= lo) & (dis < hi)]))}
      for lo, hi in ((0, 0.25), (0.25, 0.35), (0.35, 1.0))
      if ((dis >= lo) & (dis < hi)).any()}
  ep = np.array([(abs(rel(r, r['episode'])), g) for r, g in zip(runs, gap)
                 if r['episode'] is not None])
  if len(ep):
    out['one_member_per_episode'] = {
        'runs': len(ep), 'gap_median': float(np.median(ep[:, 0])),
        'members_mean_gap_median_same_runs': float(np.median(ep[:, 1])),
        'within_10': int((ep[:, 0] <= 0.1).sum())}
  out['gap_median_by_folder'] = {
      s: float(np.median([g for g, r in zip(gap, runs) if r['src'] == s]))
      for s in sorted({r['src'] for r in runs})}
  return out


if __name__ == '__main__':
  runs = load()
  print(json.dumps({
      'all': pool(runs),
      'white_noise': pool([r for r in runs if not r['correlated']]),
      'correlated': pool([r for r in runs if r['correlated']])}, indent=1))
