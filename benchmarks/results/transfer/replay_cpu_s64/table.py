"""The replay table: per run, the forward velocity the robot kept in MJX,
the model's replay of it from the same actions (open loop, the members'
mean), and the model's own forecast (the policy acting on the model's
states), as a mean velocity: its distance over its counted steps."""
import glob
import json
import os

import numpy as np

H = os.path.dirname(os.path.abspath(__file__))
rows = []
for f in sorted(glob.glob(f'{H}/transfer_*.json')):
  d = json.load(open(f))
  v = d['eval']['replay']['forward_velocity']
  dt = 0.05  # halfcheetah's control step
  m = d['eval']['model']
  rows.append((d['model_env_options']['disagreement_penalty'], d['ppo_seed'],
               d['distance'], d['mjx_return'], d['model_predicted_return'],
               v['real_mean'], v['replay_mean'],
               m['distance_mean'] / (m['length_mean'] * dt)))
print('| penalty | PPO seed | distance (m) | MJX return | forecast | MJX vel_x (m/s) '
      '| replay vel_x | forecast vel_x | replay / MJX | forecast / MJX |')
print('|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|')
for r in sorted(rows):
  print(f'| {r[0]:g} | {r[1]} | {r[2]:.2f} | {r[3]:.0f} | {r[4]:.0f} | {r[5]:.2f} | '
        f'{r[6]:.2f} | {r[7]:.2f} | {r[6] / r[5]:.2f} | {r[7] / r[5]:.2f} |')
a = np.array([r[5:] for r in rows])
print(f'\n{len(rows)} runs: r(replay, MJX) = {np.corrcoef(a[:, 1], a[:, 0])[0, 1]:+.2f}, '
      f'r(forecast, MJX) = {np.corrcoef(a[:, 2], a[:, 0])[0, 1]:+.2f}; '
      f'replay / MJX median {np.median(a[:, 1] / a[:, 0]):.2f}, '
      f'forecast / MJX median {np.median(a[:, 2] / a[:, 0]):.2f}')
