"""Session 62's ant table: the CPU's data seeds 1 to 3, fit on an H200 (fit
seeds 5 and 6) and on the CPU (fit 5, session 60). Run from
benchmarks/results/transfer: python h200_session62_tables/dataseeds.py"""
import glob, json, statistics as st

rows = []
for D in (1, 2, 3):
  runs = [('cpu', f) for f in glob.glob(f'ant_cpu_s60_dataseeds/data{D}/*.json')]
  runs += [('gpu', f) for s in (5, 6)
           for f in glob.glob(f'h200_session62_headcpud{D}s{s}/transfer_*.json')]
  for dev, f in runs:
    d = json.load(open(f))
    rows.append(dict(device=dev, data_seed=D, fit_seed=d['seed'],
                     ppo_seed=d['ppo_seed'], fall_head=d['fall_head'] is not None,
                     distance=d['distance'], mjx_return=d['mjx_return'],
                     forecast=d['model_predicted_return'],
                     train_fingerprint=d['fit']['train_fingerprint'],
                     mjx_episode_length=d['eval']['policy']['length_mean']))
L = ["# Ant, heading frame, CPU protocol (K = 3, 25-step windows, MOPO-style with "
     "the fall cost of 35), on the CPU's data seeds 1 to 3", '',
     "GPU: one NVIDIA H200, session 62 (`h200_session62_headcpud{D}s{S}/`); CPU: "
     "session 60's fit 5 on the same datasets (`ant_cpu_s60_dataseeds/data{D}/`). "
     "Made by `dataseeds.py` here.", '',
     '| data seed | device | fit | PPO seed | head | distance (m) | MJX return | '
     'forecast | MJX episode length | train fingerprint |',
     '|---|---|---|---|---|---:|---:|---:|---:|---|']
key = lambda r: (r['data_seed'], r['device'], r['fit_seed'], r['fall_head'], r['ppo_seed'])
for r in sorted(rows, key=key):
  L.append(f"| {r['data_seed']} | {r['device'].upper()} | {r['fit_seed']} | "
           f"{r['ppo_seed']} | {'yes' if r['fall_head'] else 'no'} | "
           f"{r['distance']:.2f} | {r['mjx_return']:.1f} | {r['forecast']:.0f} | "
           f"{r['mjx_episode_length']:.0f} | {r['train_fingerprint']} |")
L += ['', '| data seed | device (fits) | base: distance (m) | head: distance (m) | '
      'head further |', '|---|---|---|---|---|']
for D in (1, 2, 3):
  for dev, fits in (('cpu', '5'), ('gpu', '5, 6')):
    sel = [r for r in rows if r['device'] == dev and r['data_seed'] == D]
    b = {(r['fit_seed'], r['ppo_seed']): r for r in sel if not r['fall_head']}
    h = {(r['fit_seed'], r['ppo_seed']): r for r in sel if r['fall_head']}
    bx = [b[k]['distance'] for k in b]; hx = [h[k]['distance'] for k in b]
    L.append(f"| {D} | {dev.upper()} ({fits}) | {st.mean(bx):.2f} ± {st.stdev(bx):.2f} | "
             f"{st.mean(hx):.2f} ± {st.stdev(hx):.2f} | "
             f"{sum(h[k]['distance'] > b[k]['distance'] for k in b)} of {len(b)} |")
gpu5 = {key(r)[0:1] + key(r)[2:]: r for r in rows if r['device'] == 'gpu' and r['fit_seed'] == 5}
cpu5 = {key(r)[0:1] + key(r)[2:]: r for r in rows if r['device'] == 'cpu'}
rel = [abs(gpu5[k]['forecast'] - cpu5[k]['forecast']) / cpu5[k]['forecast'] for k in cpu5]
L += ['', f'Fit 5 on the same data, GPU against CPU: the forecasts differ by a median '
      f'{100 * st.median(rel):.1f} % (max {100 * max(rel):.1f} %) over {len(rel)} paired runs.']
open('h200_session62_tables/ant_dataseeds.md', 'w').write('\n'.join(L) + '\n')
json.dump(rows, open('h200_session62_tables/ant_dataseeds.json', 'w'), indent=1)
print('\n'.join(L[-10:]))
