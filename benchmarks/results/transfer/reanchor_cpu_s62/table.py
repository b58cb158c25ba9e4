"""Session 62's reanchor table: per run, MJX return, the 200-step forecast
and the chained forecasts (reanchorN), with gaps. Run from this folder."""
import glob, json, statistics as st
rows = []
for f in sorted(glob.glob('*/transfer_*.json')):
  d = json.load(open(f))
  fc = d['forecasts']
  rows.append((f.split('/')[0], d['ppo_seed'], d['fall_head'] is not None, d['distance'],
               d['mjx_return'], d['model_predicted_return'], d['transfer_gap'],
               {k: (v['return'], v['gap']) for k, v in fc.items()}))
L = ['| set | PPO seed | head | distance (m) | MJX return | forecast (gap) | reanchor10 | reanchor20 | reanchor50 |',
     '|---|---|---|---:|---:|---|---|---|---|']
for r in rows:
  c = lambda k: f'{r[7][k][0]:.1f} ({100 * r[7][k][1]:.0f} %)' if k in r[7] else ''
  L.append(f'| {r[0]} | {r[1]} | {"yes" if r[2] else "no"} | {r[3]:.2f} | {r[4]:.1f} | '
           f'{r[5]:.1f} ({100 * r[6]:.0f} %) | {c("reanchor10")} | {c("reanchor20")} | {c("reanchor50")} |')
L += ['', '| set | runs | gap median: 200-step | reanchor10 | reanchor20 | reanchor50 | within 10 %: 200-step / r10 / r20 / r50 |', '|---|---:|---|---|---|---|---|']
for s in sorted({(r[0], r[2]) for r in rows}):
  sel = [r for r in rows if (r[0], r[2]) == s]
  g = {k: [r[7][k][1] for r in sel] for k in ('reanchor10', 'reanchor20', 'reanchor50')}
  g0 = [r[6] for r in sel]
  med = lambda x: f'{100 * st.median(x):.0f} %'
  w = lambda x: sum(v <= 0.10 for v in x)
  L.append(f'| {s[0]}{" head" if s[1] else ""} | {len(sel)} | {med(g0)} | {med(g["reanchor10"])} | '
           f'{med(g["reanchor20"])} | {med(g["reanchor50"])} | {w(g0)} / {w(g["reanchor10"])} / {w(g["reanchor20"])} / {w(g["reanchor50"])} |')
open('table.md', 'w').write('\n'.join(L) + '\n')
print('\n'.join(L))
