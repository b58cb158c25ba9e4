import json, numpy as np
from zsl_jax import data as d, selfmodel
from zsl_jax.selfmodel.evaluation import evaluate
out = {}
for tag, dat in (('heading', 'ant_heading'), ('world', 'ant')):
  ds = d.load(f'/tmp/anth/w/data/{dat}.npz')
  train, val = ds.split(num_val_envs=5, seed=0)
  m = selfmodel.load(f'/tmp/anth/w/models/ant/single_s1{"_heading" if tag=="heading" else ""}_n25')
  rep = evaluate(m, val, horizons=(1, 2, 5, 10, 50), train=train)
  fwd = 'vel_fwd' if tag == 'heading' else 'vel_x'
  side = 'vel_side' if tag == 'heading' else 'vel_y'
  for k in ('model', 'linear', 'stays'):
    pd = rep[k]['per_dim']
    print(tag, k, 'fwd', [round(pd[h][fwd], 3) for h in pd], 'side', [round(pd[h][side], 3) for h in pd], 'pitch', [round(pd[h]['pitch'], 3) for h in pd])
  out[tag] = {k: rep[k]['per_dim'] for k in ('model', 'linear', 'stays')}
json.dump(out, open('/tmp/probe/percol.json', 'w'))
