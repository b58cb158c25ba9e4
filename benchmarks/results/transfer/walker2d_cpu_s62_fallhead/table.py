"""Session 62: walker2d's CPU fit under the MOPO-style setting and the fall
cost, with and without the fall head, paired by PPO seed. Run from here."""
import glob, json, statistics as st
runs = {}
for f in sorted(glob.glob('res/*.json')):
  d = json.load(open(f))
  runs[(d['fall_head'] is not None, d['ppo_seed'])] = d
L = ['| PPO seed | distance (m): base / head | MJX return | forecast (gap): base | head | MJX steps (of 400) | model steps |',
     '|---|---|---|---|---|---|---|']
pairs = []
for (head, p), d in sorted(runs.items()):
  if head or (True, p) not in runs:
    continue
  e = runs[(True, p)]
  pairs.append((d, e))
  L.append(f"| {p} | {d['distance']:.2f} / {e['distance']:.2f} | {d['mjx_return']:.1f} / {e['mjx_return']:.1f} | "
           f"{d['model_predicted_return']:.1f} ({100 * d['transfer_gap']:.0f} %) | {e['model_predicted_return']:.1f} ({100 * e['transfer_gap']:.0f} %) | "
           f"{d['eval']['policy']['length_mean']:.0f} / {e['eval']['policy']['length_mean']:.0f} | "
           f"{d['eval']['model']['length_mean']:.0f} / {e['eval']['model']['length_mean']:.0f} |")
a = [d['distance'] for d, _ in pairs]; b = [e['distance'] for _, e in pairs]
ra = [d['mjx_return'] for d, _ in pairs]; rb = [e['mjx_return'] for _, e in pairs]
ga = [d['transfer_gap'] for d, _ in pairs]; gb = [e['transfer_gap'] for _, e in pairs]
head = pairs[0][1]['fall_head']
L += ['', f"{len(pairs)} pairs: distance {st.mean(a):.2f} ± {st.stdev(a):.2f} against {st.mean(b):.2f} ± {st.stdev(b):.2f} m with the head "
      f"(further on {sum(y > x for x, y in zip(a, b))}); MJX return {st.mean(ra):.1f} against {st.mean(rb):.1f} "
      f"(higher on {sum(y > x for x, y in zip(ra, rb))}); gap median {100 * st.median(ga):.0f} against {100 * st.median(gb):.0f} %; "
      f"within 10 %: {sum(g <= 0.1 for g in ga)} and {sum(g <= 0.1 for g in gb)}. The head: held-out AUC {head['val_auc']:.3f}, l2 {head.get('l2')}. "
      f"Train fingerprint {pairs[0][0]['fit']['train_fingerprint']}."]
open('table.md', 'w').write('\n'.join(L) + '\n')
print('\n'.join(L))
