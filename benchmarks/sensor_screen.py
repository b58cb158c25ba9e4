"""Would more sensors help a robot's self-model? A screen before an option.

The sensor state is the paper's (``envs/sensors.py``): joint positions and
velocities, the base's world-frame linear velocity, roll, pitch and height.
A free-floating robot (ant, humanoid) has two more quantities a real IMU
gives: the body's angular rates (a gyroscope, ``gyro_x/y/z``, MuJoCo's free
joint rates in the body frame) and its heading (``sin_yaw``, ``cos_yaw``),
without which a world-frame velocity's change is not a function of the
state (the same leg push sends the body along x or along y).

This script collects one random dataset that carries every extra sensor
(the package's layout is patched in this process only, before any env is
built), then fits one self-model per variant on the *same* trajectories with
the extra columns dropped or kept, and scores each on the paper's columns
only: normalised open-loop MSE at 1 to 10, 20, 50 and 100 steps, overall and
per base dimension, beside the linear and "stays" baselines. The variants:

* ``paper``: the package's layout;
* ``gyro``: plus the three angular rates;
* ``yaw``: plus sin and cos of the heading;
* ``gyro_yaw``: plus both.

Sizes are benchmarks/transfer.py's (105 rows of 1,000 random steps, 1 row in
21 held out, fit seed --seed, hidden 256, 100-step windows), with
``--rows`` for more data. The best epoch is chosen on the validation L_seq
of all the variant's columns (the fit's monitor), extras included (a caveat
for ``yaw``, whose columns drift), or with ``--monitor paper`` on the
paper's columns only (``FitConfig.monitor_columns``). ``--base-weight W``
weighs the base's columns (velocity, roll, pitch, height) W times a joint's
in the training losses (``FitConfig.column_weights``); ``--weight-decay``
regularises the fit (AdamW). One JSON per (variant, seed, rows) in
--work-dir; CPU is enough (about 150 s an epoch on 2 cores). Humanoid's
random episodes are shorter than 100 steps: give it ``--seq-len 25``.
``--velocity-frame heading`` collects the base's horizontal velocity along
the heading (``vel_fwd``, ``vel_side``; the table's forward velocity is then
``vel_fwd``), in a data file of its own.

  python benchmarks/sensor_screen.py --variant paper --fit-epochs 8
  python benchmarks/sensor_screen.py --variant gyro --fit-epochs 8
  python benchmarks/sensor_screen.py --variant gyro_yaw --monitor paper --base-weight 4
  python benchmarks/sensor_screen.py --summary runs/sensor_screen
  python benchmarks/sensor_screen.py --tiny --variant gyro     # CPU smoke run
"""

from __future__ import annotations

import argparse
import dataclasses
import glob
import json
import os
import sys
import time
from typing import Any

import numpy as np

GYRO = ('gyro_x', 'gyro_y', 'gyro_z')
YAW = ('sin_yaw', 'cos_yaw')
EXTRA = GYRO + YAW
VARIANTS = {'paper': (), 'gyro': GYRO, 'yaw': YAW, 'gyro_yaw': EXTRA}
HORIZONS = tuple(range(1, 11)) + (20, 50, 100)
SHOWN = (1, 2, 5, 10, 50)
TINY = dict(rows=21, steps=60, hidden=32, seq_len=10)
DEFAULT_EPOCHS = 8


def install_extra_sensors(robot: str) -> None:
  """Appends EXTRA to ``robot``'s sensor layout, in this process only.

  Must run before any env of ``robot`` is built (models are cached per
  process). Free-floating robots only.
  """
  import jax.numpy as jnp
  from zsl_jax.envs import mjx_env, sensors

  make_layout, sensor_state = sensors.make_layout, sensors.sensor_state
  if mjx_env._load_model.cache_info().currsize:
    raise RuntimeError('an env was built before the sensors were patched')

  def patched_layout(name, planar, mj_model, velocity_frame='world'):
    layout = make_layout(name, planar, mj_model, velocity_frame)
    if name != robot:
      return layout
    if planar:
      raise ValueError(f'{robot} is planar: no heading or roll rates')
    return dataclasses.replace(layout, spec=sensors.SensorSpec(
        name, layout.spec.names + EXTRA))

  def patched_state(layout, qpos, qvel):
    s = sensor_state(layout, qpos, qvel)
    if layout.spec.robot != robot:
      return s
    yaw = sensors.yaw(qpos[3:7])
    # qvel[3:6]: a free joint's angular velocity, in the body frame.
    return jnp.concatenate([s, qvel[3:6],
                            jnp.stack([jnp.sin(yaw), jnp.cos(yaw)])])

  sensors.make_layout, sensors.sensor_state = patched_layout, patched_state


def keep_columns(ds, names: list[str]):
  """The dataset with only the named sensor columns (same trajectories)."""
  cols = [ds.sensor_names.index(n) for n in names]
  return dataclasses.replace(ds, obs=ds.obs[..., cols],
                             next_obs=ds.next_obs[..., cols],
                             meta=dict(ds.meta, sensor_names=list(names)))


def run(args) -> dict[str, Any]:
  install_extra_sensors(args.robot)
  from zsl_jax import data as data_lib
  from zsl_jax import selfmodel
  from zsl_jax.selfmodel import FitConfig, SelfModelConfig
  from zsl_jax.jsonio import write_json
  from zsl_jax.selfmodel.evaluation import evaluate
  from zsl_jax.selfmodel.training import JOINT_PREFIXES, fit_outcome

  rows, steps = ((TINY['rows'], TINY['steps']) if args.tiny
                 else (args.rows, 1000))
  tag = (f'{args.robot}_r{rows}x{steps}_d{args.data_seed}' +
         ('_heading' if args.velocity_frame == 'heading' else ''))
  os.makedirs(args.work_dir, exist_ok=True)
  path = os.path.join(args.work_dir, f'data_{tag}.npz')
  if not os.path.exists(path):
    t0 = time.perf_counter()
    ds = data_lib.collect(args.robot, rows * steps, num_envs=rows,
                          seed=args.data_seed, progress=args.progress,
                          velocity_frame=args.velocity_frame)
    ds.save(path, force=True)
    print(f'collected {ds.num_tuples:,} tuples in '
          f'{time.perf_counter() - t0:.0f} s -> {path}', file=sys.stderr)
  full = data_lib.load(path, robot=args.robot)
  paper = [n for n in full.sensor_names if n not in EXTRA]
  names = paper + list(VARIANTS[args.variant])
  ds = keep_columns(full, names)
  train, val = ds.split(num_val_envs=max(1, round(rows / 21)),
                        seed=args.data_seed)
  if args.tiny:
    model_cfg = SelfModelConfig(hidden_size=TINY['hidden'],
                                decoder_layers=(TINY['hidden'],))
    fit_cfg = FitConfig(seq_len=TINY['seq_len'], batch_size=32, max_epochs=1,
                        windows_per_epoch=128, val_windows=64,
                        val_batch_size=64, seed=args.seed)
    horizons = (1, 2, 5, 10)
  else:
    model_cfg = SelfModelConfig()
    fit_cfg = FitConfig(seq_len=args.seq_len, seed=args.seed,
                        max_epochs=args.fit_epochs)
    horizons = HORIZONS
  base = [n for n in paper if not n.startswith(JOINT_PREFIXES)]
  fit_cfg = dataclasses.replace(
      fit_cfg,
      monitor_columns=tuple(paper) if args.monitor == 'paper' else (),
      column_weights=tuple((n, args.base_weight) for n in base
                           if args.base_weight != 1),
      weight_decay=args.weight_decay)
  # The fit's window length names its files only where it is not the
  # default's (so earlier results keep their names).
  fit_tag = (f'{args.variant}_s{args.seed}' +
             ('' if args.tiny or args.seq_len == 100 else f'_n{args.seq_len}') +
             ('_mpaper' if args.monitor == 'paper' else '') +
             (f'_bw{args.base_weight:g}' if args.base_weight != 1 else '') +
             (f'_wd{args.weight_decay:g}' if args.weight_decay else ''))
  # More --fit-epochs than an earlier run of the same settings resumes that
  # fit (max_epochs may grow on resume; bit exact with one long fit); the
  # result is a file of its own.
  out_dir = os.path.join(args.work_dir, f'fit_{tag}_{fit_tag}')
  epochs = int(fit_cfg.max_epochs)
  t0 = time.perf_counter()
  model, hist = selfmodel.fit(train, val, model_cfg, fit_cfg, out_dir=out_dir,
                              progress=args.progress)
  fit_seconds = time.perf_counter() - t0
  rep = evaluate(model, val, horizons=horizons, train=train)
  scores = {}
  for k in ('model', 'linear', 'stays'):
    per_dim = rep[k]['per_dim']
    scores[k] = {
        'paper_columns': {h: float(np.mean([per_dim[h][n] for n in paper]))
                          for h in per_dim},
        'base': {h: {n: per_dim[h][n] for n in base} for h in per_dim}}
  result = {'kind': 'sensor_screen', 'robot': args.robot,
            'variant': args.variant, 'seed': args.seed, 'rows': rows,
            'velocity_frame': args.velocity_frame,
            'monitor': args.monitor, 'base_weight': args.base_weight,
            'fit_epochs': epochs, 'weight_decay': args.weight_decay,
            'seq_len': int(fit_cfg.seq_len),
            'steps_per_row': steps, 'data_seed': args.data_seed,
            'train_tuples': int(train.num_tuples),
            'data_fingerprint': full.fingerprint(), 'sensors': names,
            'fit': fit_outcome(hist), 'fit_seconds': fit_seconds,
            'fit_config': fit_cfg.to_dict(), 'scores': scores,
            'versions': data_lib.versions(), 'tiny': bool(args.tiny)}
  more = '' if args.tiny or epochs == DEFAULT_EPOCHS else f'_e{epochs}'
  name = f'screen_{tag}_{fit_tag}{more}{"_tiny" if args.tiny else ""}.json'
  write_json(os.path.join(args.work_dir, name), result)
  print(table([result]))
  return result


def table(results: list[dict[str, Any]]) -> str:
  """Markdown: the paper's columns at SHOWN steps, then the forward
  velocity (vel_x, or vel_fwd in the heading's frame) and pitch."""
  shown = [h for h in SHOWN if all(str(h) in r['scores']['model']
                                   ['paper_columns'] for r in results)]
  head = '/'.join(str(h) for h in shown)
  lines = [f'| robot | variant | train tuples | window n | fit seed | best '
           f'epoch | paper columns at {head} | forward velocity at {head} | '
           f'pitch at '
           f'{head} |', '|---|---|---:|---:|---:|---:|---|---|---|']
  for r in sorted(results, key=lambda r: (r['robot'], r['rows'],
                                          r.get('seq_len', 100),
                                          r['variant'], _fit_label(r),
                                          r['seed'])):
    for k in ('model', 'linear', 'stays'):
      s = r['scores'][k]
      cols = ', '.join(f'{s["paper_columns"][str(h)]:.3f}' for h in shown)
      dims = [', '.join(f'{s["base"][str(h)].get(n, float("nan")):.3f}'
                        for h in shown) for n in (_forward(r), 'pitch')]
      label = r['variant'] + _fit_label(r) + (
          ' (heading frame)' if _forward(r) == 'vel_fwd' else '')
      label = label if k == 'model' else f'{label}: {k}'
      lines.append(f'| {r["robot"]} | {label} | {r["train_tuples"]:,} | '
                   f'{r.get("seq_len", 100)} | {r["seed"]} | '
                   f'{r["fit"]["best_epoch"]} | {cols} | '
                   f'{dims[0]} | {dims[1]} |')
  return '\n'.join(lines)


def _forward(r: dict[str, Any]) -> str:
  return 'vel_fwd' if r.get('velocity_frame') == 'heading' else 'vel_x'


def _fit_label(r: dict[str, Any]) -> str:
  """How the fit differs from the paper's loss and monitor ('' if not)."""
  out = ' (monitor: paper columns)' if r.get('monitor') == 'paper' else ''
  w = r.get('base_weight', 1)
  out += f' (base weight {w:g})' if w != 1 else ''
  wd = r.get('weight_decay', 0)
  out += f' (weight decay {wd:g})' if wd else ''
  e = r.get('fit_epochs', DEFAULT_EPOCHS)
  return out + (f' ({e} epochs)' if e != DEFAULT_EPOCHS and not r['tiny']
                else '')


def summary(folders: list[str]) -> str:
  results = []
  for path in sorted(p for f in folders
                     for p in glob.glob(os.path.join(f, 'screen_*.json'))):
    with open(path) as f:
      results.append(json.load(f))
  if not results:
    raise SystemExit(f'no screen_*.json in {folders}')
  return table(results)


def parse(argv=None) -> argparse.Namespace:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='ant', choices=('ant', 'humanoid'))
  p.add_argument('--variant', choices=VARIANTS, default='paper')
  p.add_argument('--seed', type=int, default=1, help='fit seed')
  p.add_argument('--data-seed', type=int, default=0)
  p.add_argument('--rows', type=int, default=105,
                 help='random rollouts of 1,000 steps (105: 100,000 train)')
  p.add_argument('--fit-epochs', type=int, default=DEFAULT_EPOCHS)
  p.add_argument('--seq-len', type=int, default=100,
                 help="the fit's open-loop window n (L_seq's horizon)")
  p.add_argument('--monitor', choices=('all', 'paper'), default='all',
                 help="the best epoch's validation L_seq over all the "
                 "variant's columns, or over the paper's only")
  p.add_argument('--base-weight', type=float, default=1.0,
                 help="the base's columns' weight in the training losses "
                 '(a joint column: 1)')
  p.add_argument('--weight-decay', type=float, default=0.0,
                 help='AdamW weight decay of the fit (0: Adam, the default)')
  p.add_argument('--velocity-frame', choices=('world', 'heading'),
                 default='world', help="the base's horizontal velocity in "
                 "world axes or along the heading (zsl collect "
                 "--velocity-frame); the data's file name carries '_heading'")
  p.add_argument('--work-dir', default='runs/sensor_screen')
  p.add_argument('--summary', nargs='+', default=None, metavar='DIR')
  p.add_argument('--out', default=None, help='--summary: the table here')
  p.add_argument('--progress', action='store_true')
  p.add_argument('--tiny', action='store_true', help='CPU smoke sizes')
  return p.parse_args(argv)


def main(argv=None):
  args = parse(argv)
  if args.summary:
    text = summary(args.summary)
    print(text)
    if args.out:
      with open(args.out, 'w') as f:
        f.write(text + '\n')
    return text
  return run(args)


if __name__ == '__main__':
  main()
