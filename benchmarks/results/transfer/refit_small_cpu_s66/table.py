"""run.sh's rounds from the transfer records: MJX distance and return, the
forecast (members' mean) and its gap, the model's replay of the policy's
real actions (vel_x over MJX's, normalised MSE at 10 steps), the members'
disagreement along the forecast, the penalty and the fit's best validation.

    python benchmarks/results/transfer/refit_small_cpu_s66/table.py > table.md

Rows are fit seed 7's unless they say fit N (refit_seed.sh N's folders
seedN_round1 and seedN_control, in seed order); drop.sh's rows (drop/NAME)
name the fit and the member dropped, or "last" (every member at its last
epoch; its best validation column is empty: the fit's own best is not that
model's).
"""
import glob
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
RUNS = (('round0', 'r21k_', '0', '21,000 random'),
        ('round1', 'refit_penalty15', '1, raw', '+ 10,000 of round 0 seed 1\'s'),
        ('round1', 'refit_scaled', '1, scaled', '+ 10,000 of round 0 seed 1\'s'),
        ('round2', 'refit2', '2', '+ 10,000 more of round 1 seed 1\'s'),
        ('control', 'rand31k', 'control', '+ 10,000 more random'))
# refit_seed.sh N: the same two refits with fit seed N (8 in session 68)
SEEDS = sorted(int(os.path.basename(d)[4:-len('_round1')]) for d in
               glob.glob(os.path.join(HERE, 'seed*_round1')))
for s in SEEDS:
  RUNS += ((f'seed{s}_round1', 'refit_penalty15', f'1, raw, fit {s}',
            '+ 10,000 of round 0 seed 1\'s'),
           (f'seed{s}_control', 'rand31k', f'control, fit {s}',
            '+ 10,000 more random'))

# drop.sh (session 69): fits 8 and 10 (and round 0) less one member, or
# with every member at its last epoch
for d in sorted(glob.glob(os.path.join(HERE, 'drop', '*'))):
  n = os.path.basename(d)
  what = ('21,000 random' if n.startswith('r0') else
          '+ 10,000 more random' if n.startswith('c') else
          '+ 10,000 of round 0 seed 1\'s')
  RUNS += ((f'drop/{n}', n, n.replace('_', ', '), what),)

print('| round, penalty | data | PPO seed | penalty | MJX distance (m) '
      '| MJX return | forecast | gap | replay vel_x / MJX '
      '| replay MSE at 10 | disagreement | fit best val (members, best epochs) |')
print('|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|')
for sub, label, name, what in RUNS:
  files = glob.glob(os.path.join(HERE, sub, f'transfer_*_{label}*.json'))
  for f in sorted(files, key=lambda f: json.load(open(f))['ppo_seed']):
    d = json.load(open(f))
    rep = d['eval']['replay']
    v = rep['forward_velocity']
    best = ', '.join(f'{b:.3f}' for b in d['fit'].get('best_val') or [])
    best += f" (epochs {', '.join(str(e) for e in d['fit']['best_epoch'])})"
    pen = d['model_env_options']['disagreement_penalty']
    print(f"| {name} | {what} | {d['ppo_seed']} | {pen:.1f} "
          f"| {d['distance']:.2f} | {d['mjx_return']:.1f} "
          f"| {d['model_predicted_return']:.1f} "
          f"| {100 * d['transfer_gap']:.0f} % "
          f"| {v['replay_mean'] / v['real_mean']:.2f} | {rep['mse']['10']:.3f} "
          f"| {d['model_disagreement']:.3f} | {best} |")
d = json.load(open(glob.glob(os.path.join(HERE, 'round0', '*.json'))[0]))
print(f"\nRandom actions from the same starts: {d['random_distance']:.2f} m "
      f"(return {d['random_return']:.1f}).")
