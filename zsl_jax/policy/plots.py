"""Figures: learning curves, the path travelled, z over time (matplotlib Agg).

The path plot is the paper's distance figure (x-y of the base over an
episode); the z plot is its jump figure (jump, walk and an untrained policy).
Every function writes one PNG and returns its path.
"""

from __future__ import annotations

import os
from typing import Any, Mapping, Sequence

import numpy as np


def _plt():
  import matplotlib
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt
  return plt


def _save(fig, path: str) -> str:
  os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
  fig.tight_layout()
  fig.savefig(path, dpi=110)
  _plt().close(fig)
  return path


def plot_learning_curves(histories: Mapping[str, Sequence[Mapping[str, float]]],
                         path: str,
                         key: str = 'eval/episode_reward') -> str:
  """Return against env steps, one line per label (e.g. task or env).

  Args:
    histories: label -> ``train_policy``'s history (dicts with 'step', key).
    path: PNG to write.
    key: the metric on the y axis.
  """
  plt = _plt()
  fig, ax = plt.subplots(figsize=(6, 4))
  for label, hist in histories.items():
    rows = [r for r in hist if key in r]
    if not rows:
      continue
    steps = np.array([r['step'] for r in rows])
    y = np.array([r[key] for r in rows])
    line, = ax.plot(steps, y, marker='o', label=label)
    std_key = key + '_std'
    if all(std_key in r for r in rows):
      s = np.array([r[std_key] for r in rows])
      ax.fill_between(steps, y - s, y + s, color=line.get_color(), alpha=0.2)
  ax.set_xlabel('env steps (in the training env)')
  ax.set_ylabel(key.split('/')[-1].replace('_', ' '))
  ax.set_title('PPO learning curve')
  ax.grid(alpha=0.3)
  ax.legend()
  return _save(fig, path)


def plot_paths(results: Mapping[str, Mapping[str, Any]], path: str,
               labels: Sequence[str] = ('policy', 'random')) -> str:
  """The x-y path of the base, per evaluation result (paper's distance figure).

  Args:
    results: name -> ``evaluate`` result (with its 'arrays').
    path: PNG to write.
    labels: which rollouts of each result to draw.
  """
  plt = _plt()
  fig, ax = plt.subplots(figsize=(6, 5))
  colors = plt.rcParams['axes.prop_cycle'].by_key()['color']
  i = 0
  for name, res in results.items():
    for label in labels:
      arr = res.get('arrays', {}).get(label)
      if arr is None:
        continue
      c = colors[i % len(colors)]
      i += 1
      xy = arr['xy'] - arr['xy'][:, :1]  # every episode from the origin
      for e in range(xy.shape[0]):
        ax.plot(xy[e, :, 0], xy[e, :, 1], color=c, alpha=0.35, lw=1,
                label=f'{name} {label}' if e == 0 else None)
        ax.plot(xy[e, -1, 0], xy[e, -1, 1], 'o', color=c, ms=3)
  ax.set_xlabel('x (m)')
  ax.set_ylabel('y (m)')
  ax.set_title('path travelled in MJX')
  ax.axis('equal')
  ax.grid(alpha=0.3)
  ax.legend(fontsize=8)
  return _save(fig, path)


def plot_z(curves: Mapping[str, Mapping[str, np.ndarray]], path: str,
           dt: float | None = None, full: bool = False) -> str:
  """Base height over time: mean and spread over episodes, per policy.

  Args:
    curves: label (e.g. 'jump', 'walk', 'random') -> arrays with 'z'
      [E, T + 1] and 'alive' [E, T], as in ``evaluate(...)['arrays'][...]``.
    path: PNG to write.
    dt: seconds per step for the x axis (steps if None).
    full: draw 'z_full' over the whole horizon, the robot acting on after
      its episode ended (the jump task ends an episode at its height
      threshold; the paper's figure shows the robot jumping on). Otherwise
      ended episodes stop contributing. Read a full plot with care: in the
      MJCF models (brax's) only the feet of hopper, ant and humanoid touch
      the floor (walker2d: feet and torso; halfcheetah: head, thighs and
      feet), so a robot that has fallen sinks through it (hopper's base
      ends near -1 m); the episodes' fall rules end them before that.
  """
  plt = _plt()
  fig, ax = plt.subplots(figsize=(7, 4))
  for label, arr in curves.items():
    if full and 'z_full' in arr:
      z = np.asarray(arr['z_full'], float)
    else:
      z = np.asarray(arr['z'], float)
      alive = np.concatenate(
          [np.ones_like(arr['alive'][:, :1]), arr['alive']], axis=1)
      z = np.where(alive, z, np.nan)  # ended episodes stop contributing
    t = np.arange(z.shape[1]) * (dt or 1.0)
    with np.errstate(all='ignore'):
      mean = np.nanmean(z, axis=0)
      lo, hi = np.nanmin(z, axis=0), np.nanmax(z, axis=0)
    line, = ax.plot(t, mean, label=label)
    ax.fill_between(t, lo, hi, color=line.get_color(), alpha=0.2)
  ax.set_xlabel('time (s)' if dt else 'step')
  ax.set_ylabel('base z (m)')
  ax.set_title('z over time in MJX (mean, min-max over episodes)'
               + (', on after done' if full else ''))
  ax.grid(alpha=0.3)
  ax.legend()
  return _save(fig, path)
