"""Session 69's survey: do halfcheetah's penalised ensembles walk when a
member's best epoch was its first?

Reads every transfer JSON under benchmarks/results (every session's
halfcheetah runs with an ensemble of K >= 2 and a disagreement penalty),
groups the runs by fit (model folder, data fingerprint and fit time: one
fit, however many PPO seeds ran in it) and counts, for fits with and
without a member whose best validation epoch was 0, how many fits had a
run that walked (MJX distance over 2 m) and how many runs did.

    python benchmarks/results/transfer/refit_small_cpu_s66/epoch0_survey.py

drop.sh's derived models (members dropped, or last-epoch weights) are left
out: their best epochs are not a fit's choice.
"""
import collections
import glob
import json
import os

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(
    __file__)), '..', '..'))
WALK_M = 2.0

fits = collections.defaultdict(list)
for f in glob.glob(os.path.join(ROOT, '**', 'transfer_*.json'),
                   recursive=True):
  try:
    with open(f) as fh:
      d = json.load(fh)
  except (OSError, ValueError):
    continue
  fit = d.get('fit') or {}
  be = fit.get('best_epoch')
  if d.get('robot') != 'halfcheetah' or not isinstance(be, list) or len(be) < 2:
    continue
  if 'derived_from' in fit:
    continue
  if not (d.get('model_env_options') or {}).get('disagreement_penalty'):
    continue
  key = (fit.get('path'), fit.get('train_fingerprint'),
         round(float(fit.get('fit_s', 0)), 1))
  fits[key].append((os.path.relpath(f, ROOT), float(d['distance']), be))

print('| fits | with a member at epoch 0 | fits | fits with a walk (> 2 m) '
      '| runs | runs that walk | mean distance (m) |')
print('|---|---|---:|---:|---:|---:|---:|')
for e0 in (True, False):
  group = [v for v in fits.values() if (min(v[0][2]) == 0) == e0]
  runs = [r for v in group for r in v]
  mean = sum(r[1] for r in runs) / max(len(runs), 1)
  print(f"| halfcheetah, penalised, K >= 2 | {'yes' if e0 else 'no'} "
        f"| {len(group)} | {sum(any(r[1] > WALK_M for r in v) for v in group)} "
        f"| {len(runs)} | {sum(r[1] > WALK_M for r in runs)} | {mean:.2f} |")
print('\nFits with a member at epoch 0, and fits without a walk:')
for v in fits.values():
  if min(v[0][2]) == 0 or not any(r[1] > WALK_M for r in v):
    print(f"- {os.path.dirname(v[0][0])}: best epochs {v[0][2]}, "
          f"distances {', '.join(f'{r[1]:.2f}' for r in v)}")
