"""Session 71: which epoch each member of every fit of the small-start loop
would have kept under each validation monitor (FitConfig.monitor), read
from the fits' own per-epoch validation history (no refit: the monitor
does not change training when the fit never stops early, as none of these
6-epoch fits did), with the fit's own rule (training.Members: an epoch
counts where it improves on the best by min_delta, relative).

    python benchmarks/results/transfer/refit_small_cpu_s66/monitor_survey.py [/tmp/mbs] > monitor_survey.md
"""
import glob
import json
import os
import sys

import numpy as np

from zsl_jax.selfmodel.training import Members

M = sys.argv[1] if len(sys.argv) > 1 else '/tmp/mbs'
# The loop's fits as they ran (refit_seed.sh, keep_seed.sh): work dir ->
# name. Round 2 (w2) is session 67's second round.
FITS = {'w0': 'round 0 (21,000 random), fit 7',
        'w1': '+ 10,000 of the policy\'s, fit 7',
        'wc': '+ 10,000 more random, fit 7',
        'w2': 'round 2, fit 7'}
for s in range(8, 13):
  FITS[f'w1_s{s}'] = f'+ 10,000 of the policy\'s, fit {s}'
  FITS[f'wc_s{s}'] = f'+ 10,000 more random, fit {s}'
MONITORS = ('seq', 'single', 'recon', 'loss')


def best_epochs(vals: list[list[float]], min_delta: float) -> list[int]:
  """Each member's kept epoch, by the fit's own early-stopping record
  (training.Members): vals [epochs][members]."""
  members = Members(len(vals[0]))
  early = members.initial()
  for epoch, scores in enumerate(vals):
    early, _ = members.update(early, np.asarray(scores), epoch, min_delta)
  return early['best_epoch']


print('| fit | epochs run | ' + ' | '.join(MONITORS) + ' |')
print('|---|---:|' + '---|' * len(MONITORS))
counts = {m: [0, 0, 0] for m in MONITORS}  # members at epoch 0, at last, all
for w, name in FITS.items():
  paths = sorted(glob.glob(os.path.join(M, w, 'models', 'halfcheetah',
                                        'ensemble_k3_s*')))
  paths = [p for p in paths if p.rsplit('_s', 1)[1].isdigit()]
  if not paths:
    continue
  train = os.path.join(paths[0], 'train')
  last = max(int(d) for d in os.listdir(train) if d.isdigit())
  meta = json.load(open(os.path.join(train, str(last), 'record', 'metadata')))
  hist, cfg = meta['history'], meta['fit_config']
  assert cfg['monitor'] == 'seq', (w, cfg['monitor'])
  run = len(hist['epoch'])
  cells = []
  for m in MONITORS:
    be = best_epochs(hist[f'val_{m}'], cfg['min_delta'])
    if m == 'seq':  # the rule reproduces the fit's own choice
      assert be == meta['early_stop']['best_epoch'], (w, be, meta['early_stop'])
    counts[m][0] += sum(e == 0 for e in be)
    counts[m][1] += sum(e == run - 1 for e in be)
    counts[m][2] += len(be)
    cells.append(', '.join(map(str, be)))
  print(f'| {name} | {run} | ' + ' | '.join(cells) + ' |')
print()
for m, (zero, at_last, n) in counts.items():
  print(f'{m}: {zero} of {n} members at epoch 0, {at_last} at the last epoch')
