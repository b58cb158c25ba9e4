"""Each round of run.sh's loop, from the transfer records: MJX distance and
return, the forecast (members' mean) and its gap, the model's replay of the
policy's real actions (vel_x over MJX's, normalised MSE at 10 steps), the
members' disagreement along the forecast, and the fit's best validation.

    python benchmarks/results/transfer/refit_cpu_s65/table.py > table.md
"""
import glob
import json
import os

HERE = os.path.dirname(os.path.abspath(__file__))
ROUNDS = (('random', '105,000 random (the cached fit 7)'),
          ('refit', '+ 10,000 of round 0 seed 1\'s policy'),
          ('refit2', '+ 10,000 more of round 1\'s three policies'))

print('| round | data | PPO seed | MJX distance (m) | MJX return | forecast '
      '| gap | replay vel_x / MJX | replay MSE at 10 | disagreement '
      '| fit best val (members) |')
print('|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|')
for i, (sub, what) in enumerate(ROUNDS):
  for f in sorted(glob.glob(os.path.join(HERE, sub, '*.json')),
                  key=lambda f: json.load(open(f))['ppo_seed']):
    d = json.load(open(f))
    rep = d['eval']['replay']
    v = rep['forward_velocity']
    best = ', '.join(f'{b:.3f}' for b in d['fit']['best_val'])
    print(f"| {i} | {what} | {d['ppo_seed']} | {d['distance']:.2f} "
          f"| {d['mjx_return']:.1f} | {d['model_predicted_return']:.1f} "
          f"| {100 * d['transfer_gap']:.0f} % "
          f"| {v['replay_mean'] / v['real_mean']:.2f} | {rep['mse']['10']:.3f} "
          f"| {d['model_disagreement']:.3f} | {best} |")
