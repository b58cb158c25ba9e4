"""u0 / u1: the round-0 and refit ensembles' mean disagreement over open loops
of the random dataset's held-out rows (the split transfer.py's round 0 used),
25 steps (the fit's seq_len), and its ratio.

    python scale.py RANDOM.npz W0 W1 > scale.json
"""
import glob
import json
import os
import sys

from zsl_jax import data, selfmodel

random_npz, w0, w1 = sys.argv[1:4]
ds = data.load(random_npz)
_, val = ds.split(num_val_envs=max(1, round(ds.num_envs / 21)), seed=0)
out = {'random_data': random_npz, 'val_rows': int(val.num_envs)}
for name, w in (('round0', w0), ('round1', w1)):
  path, = glob.glob(os.path.join(w, 'models', '*', 'ensemble_k3_s7'))
  model = selfmodel.load(path)
  stats = selfmodel.disagreement_stats(model, val, horizon=25)
  out[name] = {'path': path, 'mean': stats['mean'],
               'quantiles': stats['quantiles'], 'horizon': stats['horizon']}
out['ratio'] = out['round0']['mean'] / out['round1']['mean']
print(json.dumps(out, indent=1))
