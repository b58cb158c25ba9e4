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
from statistics import median

HERE = os.path.dirname(os.path.abspath(__file__))
# fit name: (the best-epoch runs' folder and label, the last-epoch runs')
FITS = {'round 0 (21,000 random), fit 7': ('round0', 'r21k_', 'drop/r0_last',
                                           'r0_last')}
for s in (7, 8, 9, 10):
  pol = ('round1', 'refit_penalty15') if s == 7 else (f'seed{s}_round1',
                                                      'refit_penalty15')
  ctl = ('control', 'rand31k') if s == 7 else (f'seed{s}_control', 'rand31k')
  FITS[f'+ 10,000 of the policy\'s, fit {s}'] = (*pol, f'drop/f{s}_last',
                                                 f'f{s}_last')
  FITS[f'+ 10,000 more random, fit {s}'] = (*ctl, f'drop/c{s}_last',
                                           f'c{s}_last')
# keep_seed.sh S (session 70): both models of one fit, through
# transfer.py --fit-keep
for d in sorted(glob.glob(os.path.join(HERE, 'seed*_*_last'))):
  sub = os.path.basename(d)[:-len('_last')]
  s = int(sub[4:].split('_')[0])
  arm, label = (('+ 10,000 of the policy\'s', 'refit_penalty15')
                if sub.endswith('round1') else
                ('+ 10,000 more random', 'rand31k'))
  FITS[f'{arm}, fit {s} (--fit-keep)'] = (sub, label, sub + '_last', label)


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
gaps = {'best': [], 'last': []}
by_stuck = {True: [], False: []}  # fits with a member at epoch 0, without
same = []  # fits whose two models are one
for name, (sub, label, last_sub, last_label) in FITS.items():
  best, last = runs(sub, label), runs(last_sub, last_label)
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
  stuck = 0 in best[seeds[0]]['fit']['best_epoch']
  ran = best[seeds[0]]['fit']['epochs_run']
  if all(e == ran - 1 for e in best[seeds[0]]['fit']['best_epoch']):
    same.append(name)  # every member's best is its last: one model
    continue
  for p in seeds:
    diffs.append(last[p]['distance'] - best[p]['distance'])
    by_stuck[stuck].append((best[p]['distance'], last[p]['distance']))
    for k, rs in (('best', best), ('last', last)):
      tally[k][0] += rs[p]['distance']
      tally[k][1] += walks(rs[p])
      tally[k][2] += rs[p]['transfer_gap'] <= 0.10
      gaps[k].append(rs[p]['transfer_gap'])
    pairs += 1
if same:
  print(f"\n{'; '.join(same)}: every member's best epoch is its last, so "
        'both rows are one model (left out below).')
n = len(diffs)
mean = sum(diffs) / n
sd = math.sqrt(sum((x - mean) ** 2 for x in diffs) / (n - 1))
print(f'\nOver {n} pairs ({n // 3} fits x 3 PPO seeds): best epochs '
      f"{tally['best'][0] / n:.2f} m, {tally['best'][1]} walks (> 2 m), "
      f"{tally['best'][2]} within 10 %; last epochs "
      f"{tally['last'][0] / n:.2f} m, {tally['last'][1]} walks, "
      f"{tally['last'][2]} within 10 %; last minus best {mean:+.2f} m "
      f'(SD {sd:.2f}, SE {sd / math.sqrt(n):.2f}), further on '
      f'{sum(x > 0 for x in diffs)} of {n}. Median gap: best '
      f"{100 * median(gaps['best']):.0f} %, last "
      f"{100 * median(gaps['last']):.0f} %.")
for stuck, prs in by_stuck.items():
  if prs:
    print(f"{'With' if stuck else 'Without'} a member kept at epoch 0: "
          f'{len(prs)} pairs, best {sum(b for b, _ in prs) / len(prs):.2f} m, '
          f'last {sum(x for _, x in prs) / len(prs):.2f} m, last further on '
          f'{sum(x > b for b, x in prs)}.')
