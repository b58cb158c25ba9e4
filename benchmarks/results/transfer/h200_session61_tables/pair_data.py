"""Session 61: ant's GPU fits 4 to 7 on the CPU's data (h200_session61_headcpu*)
against the same fit and PPO seeds on the GPU's own data (h200_session60_head*),
pair by pair. Run from benchmarks/results/transfer:
  python h200_session61_tables/pair_data.py > h200_session61_tables/ant_data_pairs.md
"""
import glob, json, os
import numpy as np

def runs(pattern):
  out = {}
  for p in glob.glob(os.path.join(pattern, 'transfer_ant_*.json')):
    d = json.load(open(p))
    head = d['label'].endswith('fall_head')
    out[(d['seed'], d['ppo_seed'], head)] = d
  return out

gpu, cpu = runs('h200_session60_head[4-7]'), runs('h200_session61_headcpu[4-7]')
keys = sorted(set(gpu) & set(cpu))
print('| fit | PPO seed | head | distance (m): GPU data / CPU data | MJX return | forecast | '
      'episode length (MJX) | held-out error at 10 |')
print('|---|---|---|---|---|---|---|---|')
for k in keys:
  g, c = gpu[k], cpu[k]
  print(f'| {k[0]} | {k[1]} | {"yes" if k[2] else "no"} | {g["distance"]:.2f} / {c["distance"]:.2f} | '
        f'{g["mjx_return"]:.1f} / {c["mjx_return"]:.1f} | {g["model_predicted_return"]:.0f} / '
        f'{c["model_predicted_return"]:.0f} | {g["eval"]["policy"]["length_mean"]:.0f} / '
        f'{c["eval"]["policy"]["length_mean"]:.0f} | {g["fit"]["open_loop"]["model"]["10"]:.3f} / '
        f'{c["fit"]["open_loop"]["model"]["10"]:.3f} |')
print()
print('| head | pairs | distance (m): GPU data / CPU data | CPU data further | Δ distance (SE) | '
      'MJX return | CPU data higher | Δ return (SE) |')
print('|---|---|---|---|---|---|---|---|')
for head in (False, True):
  ks = [k for k in keys if k[2] == head]
  dg = np.array([gpu[k]['distance'] for k in ks]); dc = np.array([cpu[k]['distance'] for k in ks])
  rg = np.array([gpu[k]['mjx_return'] for k in ks]); rc = np.array([cpu[k]['mjx_return'] for k in ks])
  se = lambda x: x.std(ddof=1) / np.sqrt(len(x))
  print(f'| {"yes" if head else "no"} | {len(ks)} | {dg.mean():.2f} ± {dg.std():.2f} / '
        f'{dc.mean():.2f} ± {dc.std():.2f} | {(dc > dg).sum()} of {len(ks)} | '
        f'{(dc - dg).mean():+.2f} ({se(dc - dg):.2f}) | {rg.mean():.1f} / {rc.mean():.1f} | '
        f'{(rc > rg).sum()} of {len(ks)} | {(rc - rg).mean():+.1f} ({se(rc - rg):.1f}) |')
