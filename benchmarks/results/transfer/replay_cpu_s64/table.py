"""The replay table: per run, the forward velocity the robot kept in MJX,
the model's replay of it from the same actions (open loop, the members'
mean), and the model's own forecast (the policy acting on the model's
states), as a mean velocity: its distance over its counted steps."""
import glob
import json
import os

import numpy as np

H = os.path.dirname(os.path.abspath(__file__))
DT = 0.05  # halfcheetah's control step
rows = []
for data, folder in (('white noise', H), ('correlated', f'{H}/correlated')):
  for f in sorted(glob.glob(f'{folder}/transfer_*.json')):
    d = json.load(open(f))
    v = d['eval']['replay']['forward_velocity']
    m = d['eval']['model']
    rows.append((data, d['model_env_options']['disagreement_penalty'], d['ppo_seed'],
                 d['distance'], v['real_mean'], v['replay_mean'],
                 m['distance_mean'] / (m['length_mean'] * DT)))
print('| data | penalty | PPO seed | distance (m) | MJX vel_x (m/s) | replay vel_x '
      '| forecast vel_x | replay / MJX | forecast / MJX |')
print('|---|---:|---:|---:|---:|---:|---:|---:|---:|')
for r in sorted(rows, key=lambda r: (r[0] != 'white noise', r[1], r[2])):
  print(f'| {r[0]} | {r[1]:g} | {r[2]} | {r[3]:.2f} | {r[4]:.2f} | {r[5]:.2f} | '
        f'{r[6]:.2f} | {r[5] / r[4]:.2f} | {r[6] / r[4]:.2f} |')
print()
for data in ('white noise', 'correlated'):
  a = np.array([r[4:] for r in rows if r[0] == data])
  if len(a) < 2:
    continue
  miss = np.abs(a[:, 1] / a[:, 0] - 1)
  print(f'{data}, {len(a)} runs: r(replay, MJX) = {np.corrcoef(a[:, 1], a[:, 0])[0, 1]:+.2f}, '
        f'r(forecast, MJX) = {np.corrcoef(a[:, 2], a[:, 0])[0, 1]:+.2f}; replay / MJX '
        f'median {np.median(a[:, 1] / a[:, 0]):.2f}, {int((miss <= 0.1).sum())} within 10 %, '
        f'{int((miss > 0.15).sum())} off by more than 15 %')
