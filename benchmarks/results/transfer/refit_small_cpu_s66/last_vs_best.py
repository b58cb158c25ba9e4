"""Session 70: each fit of the small-start loop with its members at their
best epoch on the validation monitor (the fit as it ran) against the same
fit with every member at its last epoch (drop.sh's `last` rows), paired by
PPO seed (same MJX starts): MJX distance, forecast gap, and the paired
difference over every fit.

    python benchmarks/results/transfer/refit_small_cpu_s66/last_vs_best.py > last_vs_best.md
"""
import glob
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
# fit name: (the best-epoch runs' folder and label, the last-epoch folder)
FITS = {'round 0 (21,000 random), fit 7': ('round0', 'r21k_', 'r0_last')}
for s in (7, 8, 9, 10):
  pol = ('round1', 'refit_penalty15') if s == 7 else (f'seed{s}_round1',
                                                      'refit_penalty15')
  ctl = ('control', 'rand31k') if s == 7 else (f'seed{s}_control', 'rand31k')
  FITS[f'+ 10,000 of the policy\'s, fit {s}'] = (*pol, f'f{s}_last')
  FITS[f'+ 10,000 more random, fit {s}'] = (*ctl, f'c{s}_last')


def runs(sub: str, label: str) -> dict[int, dict]:
  out = {}
  for f in glob.glob(os.path.join(HERE, sub, f'transfer_*_{label}*.json')):
    d = json.load(open(f))
    out[d['ppo_seed']] = d
  return out


def walks(d) -> bool:
  return d['distance'] > 2.0  # epoch0_survey.py's line


print('| fit | best epochs | best: distance (m), seeds 1 / 11 / 12 | gap '
      '| last: distance (m) | gap | last further |')
print('|---|---|---|---|---|---|---:|')
diffs, pairs, tally = [], 0, {'best': [0, 0, 0], 'last': [0, 0, 0]}
for name, (sub, label, last_dir) in FITS.items():
  best, last = runs(sub, label), runs(os.path.join('drop', last_dir), last_dir)
  seeds = sorted(set(best) & set(last))
  if not seeds:
    continue
  epochs = ', '.join(str(e) for e in best[seeds[0]]['fit']['best_epoch'])
  fmt = lambda rs, k: ' / '.join(
      f"{rs[p][k]:.2f}" if k == 'distance' else f"{100 * rs[p][k]:.0f} %"
      for p in seeds)
  further = sum(last[p]['distance'] > best[p]['distance'] for p in seeds)
  print(f"| {name} | {epochs} | {fmt(best, 'distance')} "
        f"| {fmt(best, 'transfer_gap')} | {fmt(last, 'distance')} "
        f"| {fmt(last, 'transfer_gap')} | {further} of {len(seeds)} |")
  for p in seeds:
    diffs.append(last[p]['distance'] - best[p]['distance'])
    for k, rs in (('best', best), ('last', last)):
      tally[k][0] += rs[p]['distance']
      tally[k][1] += walks(rs[p])
      tally[k][2] += rs[p]['transfer_gap'] <= 0.10
    pairs += 1
n = len(diffs)
mean = sum(diffs) / n
sd = math.sqrt(sum((x - mean) ** 2 for x in diffs) / (n - 1))
print(f'\nOver {n} pairs ({n // 3} fits x 3 PPO seeds): best epochs '
      f"{tally['best'][0] / n:.2f} m, {tally['best'][1]} walks (> 2 m), "
      f"{tally['best'][2]} within 10 %; last epochs "
      f"{tally['last'][0] / n:.2f} m, {tally['last'][1]} walks, "
      f"{tally['last'][2]} within 10 %; last minus best {mean:+.2f} m "
      f'(SD {sd:.2f}, SE {sd / math.sqrt(n):.2f}), further on '
      f'{sum(x > 0 for x in diffs)} of {n}.')
