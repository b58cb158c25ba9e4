"""Session 62: PPO trained with and without reanchor_every=20 (200-step
episodes from MJX resets, the disagreement penalty 10; ant also the fall
cost 35), paired by PPO seed. Run from this folder."""
import glob, json, statistics as st
runs = {}
for f in sorted(glob.glob('train_*/*.json')):
  d = json.load(open(f))
  re = d['model_env_options'].get('reanchor_every', 0)
  runs[(d['robot'], re, d['ppo_seed'])] = d
L = ['| robot | PPO seed | distance (m): plain / reanchor 20 | MJX return | forecast (gap): plain | reanchor-trained |',
     '|---|---|---|---|---|---|']
summ = {}
for (robot, re, p), d in sorted(runs.items()):
  if re:
    continue
  e = runs[(robot, 20, p)]
  L.append(f"| {robot} | {p} | {d['distance']:.2f} / {e['distance']:.2f} | {d['mjx_return']:.1f} / {e['mjx_return']:.1f} | "
           f"{d['model_predicted_return']:.0f} ({100 * d['transfer_gap']:.0f} %) | {e['model_predicted_return']:.0f} ({100 * e['transfer_gap']:.0f} %) |")
  summ.setdefault(robot, []).append((d, e))
L += ['', '| robot | pairs | distance (m): plain / reanchor 20 | further | gap median: plain / reanchor 20 | within 10 % |', '|---|---:|---|---|---|---|']
for robot, pairs in summ.items():
  a = [d['distance'] for d, _ in pairs]; b = [e['distance'] for _, e in pairs]
  ga = [d['transfer_gap'] for d, _ in pairs]; gb = [e['transfer_gap'] for _, e in pairs]
  L.append(f"| {robot} | {len(pairs)} | {st.mean(a):.2f} ± {st.stdev(a):.2f} / {st.mean(b):.2f} ± {st.stdev(b):.2f} | "
           f"{sum(y > x for x, y in zip(a, b))} of {len(a)} | {100 * st.median(ga):.0f} / {100 * st.median(gb):.0f} % | "
           f"{sum(g <= 0.1 for g in ga)} / {sum(g <= 0.1 for g in gb)} |")
open('train_table.md', 'w').write('\n'.join(L) + '\n')
print('\n'.join(L))
