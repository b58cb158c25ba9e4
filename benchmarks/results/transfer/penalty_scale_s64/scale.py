"""Issue 7: would a penalty scaled by the ensemble's own disagreement on the
data set its honest point? Halfcheetah's MOPO-style runs (dataset starts,
20-step model episodes), every fit with a recorded data disagreement: per fit
the members' median disagreement on held-out windows of the data (the fit
record's ``disagreement``, 100-step open loops), the policies' own
disagreement, and the forecast's signed gap (forecast - MJX) / |MJX| per
penalty. A penalty c / d50 would charge each fit by its own scale.

  cd benchmarks/results/transfer && python penalty_scale_s64/scale.py > penalty_scale_s64/scale.md
"""
import numpy as np

from mopo_runs import mopo_runs

fits = {}
for f, d in mopo_runs():
  o = d['model_env_options']
  q = (d['fit'].get('disagreement') or {}).get('quantiles', {})
  if '0.5' not in q:
    continue
  key = (d['fit']['train_fingerprint'], d['seed'])  # one dataset, several fit seeds
  fit = fits.setdefault(key, dict(
      K=d['members'], device=d['device'], d50=q['0.5'], d90=q['0.9'],
      correlated=d['action_correlation'] not in (0, 0.0), runs={}, src=set()))
  fit['src'].add(f.split('/')[0])
  seed = d['ppo_seed']
  fit['runs'].setdefault(o['disagreement_penalty'], {})[seed] = (
      (d['model_predicted_return'] - d['mjx_return']) / abs(d['mjx_return']),
      d['model_disagreement'], d['distance'])

print('| fit | K | card | data | d50 | d90 | penalty | PPO seeds | signed gap median '
      '| policy disagreement | distance (m) | penalty x d_policy / d50 |')
print('|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|')
groups = {}
for key, fit in sorted(fits.items(), key=lambda kv: (kv[1]['K'], kv[1]['d50'])):
  for pen, runs in sorted(fit['runs'].items()):
    sg, dp, dist = (np.array(v) for v in zip(*runs.values()))
    print(f"| {key[0][:8]} s{key[1]} | {fit['K']} | {fit['device'].replace('NVIDIA ', '')} | "
          f"{'correlated' if fit['correlated'] else 'white'} | {fit['d50']:.3f} | "
          f"{fit['d90']:.3f} | {pen:g} | {len(sg)} | {100 * np.median(sg):+.0f} % | "
          f"{dp.mean():.3f} | {dist.mean():.1f} | {pen * dp.mean() / fit['d50']:.1f} |")
    if pen == 10:
      groups.setdefault(fit['K'], []).append((fit['d50'], np.median(sg)))
for k, g in sorted(groups.items()):
  d50, sg = np.array(g).T
  print(f'\nK = {k}, penalty 10: {len(g)} fits, d50 {d50.min():.3f} to {d50.max():.3f} '
        f'(median {np.median(d50):.3f}), median signed gap {100 * np.median(sg):+.0f} %')
