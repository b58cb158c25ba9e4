"""The paper's data-efficiency table from ``data_efficiency.py``'s JSON files.

For each model-trained run (robot, data size, seed), the data reduction
factor is

    real steps the baseline PPO needs to reach the run's MJX return
    -------------------------------------------------------------------
    real tuples the self-model used (training + validation)

The baseline curve of a robot is the mean over its baseline seeds (MJX
return against real steps); "needs to reach" is the first crossing of its
running maximum, linearly interpolated between evaluations. A run whose
return the baseline never reaches gets a lower bound (the baseline's last
step), marked ``>``; one at or below the untrained policy's return gets the
curve's first step (usually 0). The table gives mean and standard deviation
over seeds beside the paper's factors, and a plot shows the baseline curves
with the model-trained returns as horizontal lines. Runs of a variant
(``data_efficiency.py --members 5 --disagreement-penalty 10 ...``) get rows
of their own, under their label, beside the paper's method's. Runs in the
heading's velocity frame (``--velocity-frame heading``) are measured against
baselines of that frame only (the walk rewards another velocity there), in
rows and plots of their own ("ant (heading)").

  python benchmarks/summarize.py runs/data_efficiency --out table.md \\
      --plot data_efficiency.png
"""

from __future__ import annotations

import argparse
import glob
import json
import os
from collections import defaultdict
from typing import Any

import numpy as np

# The paper's table ("Self-Model" column: multiple of the self-model's data
# that vanilla PPO needs for the same result). Walker2D is not in it.
PAPER = {
    'hopper': {1_000: 40.0, 10_000: 11.1, 100_000: 1.5},
    'halfcheetah': {1_000: 118.0, 10_000: 14.7, 100_000: 1.67},
    'ant': {1_000: 212.0, 10_000: 21.5, 100_000: 5.5},
    'humanoid': {1_000: 526.0, 10_000: 33.9, 100_000: 10.0},
}
SIZES = (1_000, 10_000, 100_000)


def frame_of(d: dict) -> str:
  """A run's velocity frame ('world' in files written before the option)."""
  return d.get('velocity_frame') or 'world'


def frame_rank(frame: str) -> tuple[bool, str]:
  """Sorts a robot's world frame before its others, in the table, the plot
  and the provenance alike."""
  return frame != 'world', frame


def robot_name(robot: str, frame: str) -> str:
  """The table's and plot's name of a robot in a frame: 'ant (heading)'."""
  return robot if frame == 'world' else f'{robot} ({frame})'


def load(paths: list[str]) -> tuple[list[dict], list[dict]]:
  """(model-trained records, baseline records) from files or folders.

  Each record gets ``source``: the name of the file it came from.
  """
  files = []
  for p in paths:
    files += sorted(glob.glob(os.path.join(p, '*.json'))) if os.path.isdir(
        p) else [p]
  models, baselines = [], []
  for f in files:
    with open(f) as fh:
      try:
        d = json.load(fh)
      except json.JSONDecodeError:
        continue
    if not isinstance(d, dict):
      continue
    d.setdefault('source', os.path.basename(f))
    if d.get('kind') == 'model':
      models.append(d)
    elif d.get('kind') == 'baseline':
      baselines.append(d)
  return models, baselines


def baseline_curve(b: dict) -> tuple[np.ndarray, np.ndarray]:
  """(steps [K], returns [K]) of one baseline file, NaN where missing.

  A file with an ``early_curve`` (a short run of the same settings,
  evaluated after every update) gives its curve up to that run's end and
  the long run's beyond.
  """
  def arrays(c):
    return (np.asarray(c['steps'], float),
            np.asarray([np.nan if v is None else v for v in c['return']], float))
  s, r = arrays(b['curve'])
  if b.get('early_curve'):
    es, er = arrays(b['early_curve'])
    later = s > es.max()
    s, r = np.concatenate([es, s[later]]), np.concatenate([er, r[later]])
  return s, r


def mean_curve(baselines: list[dict]) -> tuple[np.ndarray, np.ndarray]:
  """(steps [K], mean return [K]) over seeds, on the first seed's steps."""
  steps, _ = baseline_curve(baselines[0])
  curves = []
  for b in baselines:
    s, r = baseline_curve(b)
    ok = np.isfinite(r)
    # Seeds of other lengths: compare only where every curve has data.
    curves.append(np.where(steps <= s[ok].max(), np.interp(steps, s[ok], r[ok]),
                           np.nan))
  ret = np.mean(curves, axis=0)
  keep = np.isfinite(ret)
  return steps[keep], ret[keep]


def steps_to_reach(steps: np.ndarray, returns: np.ndarray,
                   target: float) -> tuple[float, bool]:
  """Real steps where the curve's running max first reaches ``target``.

  Args:
    steps: [K] increasing env steps.
    returns: [K] returns at those steps.
    target: the return to reach.

  Returns:
    (steps, reached); not reached: (the last step, False).
  """
  best = np.maximum.accumulate(returns)
  hit = np.nonzero(best >= target)[0]
  if not len(hit):
    return float(steps[-1]), False
  i = int(hit[0])
  if i == 0:
    return float(steps[0]), True
  r0, r1 = best[i - 1], best[i]
  frac = (target - r0) / (r1 - r0) if r1 > r0 else 1.0
  return float(steps[i - 1] + frac * (steps[i] - steps[i - 1])), True


def factors(models: list[dict], baselines: list[dict]) -> list[dict]:
  """One row per model-trained run: its factor against the curve of its
  robot, task and velocity frame."""
  by_robot = defaultdict(list)
  for b in baselines:
    by_robot[(b['robot'], b['task'], frame_of(b))].append(b)
  out = []
  for m in models:
    bs = by_robot.get((m['robot'], m['task'], frame_of(m)))
    row = {k: m[k] for k in ('robot', 'task', 'tuples', 'seed', 'mjx_return',
                             'real_tuples')}
    row['velocity_frame'] = frame_of(m)
    row['variant'] = m.get('variant') or ''  # '': the paper's method
    if not bs:
      row.update(factor=None, reached=None, baseline_steps=None)
    else:
      s, r = mean_curve(bs)
      need, reached = steps_to_reach(s, r, m['mjx_return'])
      row.update(baseline_steps=need, reached=reached,
                 factor=need / m['real_tuples'])
    out.append(row)
  return out


def spread(values: list[float], fmt: str) -> str:
  """'mean ± std (min to max)' over seeds; one seed: the value alone."""
  if len(values) == 1:
    return format(values[0], fmt)
  v = np.asarray(values, float)
  return (f'{format(v.mean(), fmt)} ± {format(v.std(), ".2g")} '
          f'({format(v.min(), fmt)} to {format(v.max(), fmt)})')


def seeds(n: int) -> str:
  return f'{n} seed{"" if n == 1 else "s"}'


def variant_name(variant: str) -> str:
  return variant or 'self-model'


def table(rows: list[dict]) -> tuple[str, list[dict]]:
  """The markdown table (robot and frame x variant x size) and its cells.

  The variant column appears once a variant's run is there; the paper's
  method's rows come first, as "self-model"; a robot's heading-frame rows
  follow its world-frame ones.
  """
  cells = defaultdict(list)
  for r in rows:
    cells[(r['robot'], frame_of(r), r.get('variant', ''), r['tuples'])
          ].append(r)
  robots = sorted({(r['robot'], frame_of(r)) for r in rows},
                  key=lambda x: (list(PAPER).index(x[0]) if x[0] in PAPER
                                 else 99, x[0], *frame_rank(x[1])))
  variants = sorted({r.get('variant', '') for r in rows})
  named = variants != ['']
  sizes = sorted({r['tuples'] for r in rows} | set(SIZES))
  lines = ['| robot | ' + ('variant | ' if named else '') + 'tuples | seeds | '
           'MJX return | factor | paper |',
           '|---|' + ('---|' if named else '') + '---:|---:|---:|---:|---:|']
  out = []
  for (robot, frame), variant, n in ((r, v, n) for r in robots
                                     for v in variants for n in sizes):
    rs = cells.get((robot, frame, variant, n))
    paper = PAPER.get(robot, {}).get(n)
    if not rs:
      continue
    f = [r['factor'] for r in rs if r['factor'] is not None]
    ret = [r['mjx_return'] for r in rs]
    bound = any(r['reached'] is False for r in rs)
    cell = {'robot': robot, 'velocity_frame': frame, 'variant': variant,
            'tuples': n,
            'seeds': len(rs),
            'return_mean': float(np.mean(ret)),
            'factor_mean': float(np.mean(f)) if f else None,
            'factor_std': float(np.std(f)) if f else None,
            'lower_bound': bound, 'paper': paper}
    out.append(cell)
    fs = ('n/a (no baseline)' if not f else
          f'{">" if bound else ""}{spread(f, ".3g")}')
    warn = ' (<3 seeds)' if len(rs) < 3 else ''
    lines.append(f'| {robot_name(robot, frame)} | '
                 + (f'{variant_name(variant)} | ' if named else '')
                 + f'{n:,} | {len(rs)}{warn} | '
                 f'{spread(ret, ".4g")} | {fs} | '
                 f'{paper if paper is not None else "-"} |')
  return '\n'.join(lines), out


def plot(models: list[dict], baselines: list[dict], path: str) -> str:
  import matplotlib
  matplotlib.use('Agg')
  import matplotlib.pyplot as plt
  # A panel per robot and velocity frame, each run on its own frame's.
  robots = sorted({(b['robot'], frame_of(b)) for b in baselines}
                  | {(m['robot'], frame_of(m)) for m in models},
                  key=lambda x: (x[0], *frame_rank(x[1])))
  fig, axes = plt.subplots(1, max(len(robots), 1),
                           figsize=(5 * max(len(robots), 1), 4), squeeze=False)
  for ax, (robot, frame) in zip(axes[0], robots):
    bs = [b for b in baselines if (b['robot'], frame_of(b)) == (robot, frame)]
    ms = [m for m in models if (m['robot'], frame_of(m)) == (robot, frame)]
    for b in bs:
      ax.plot(*baseline_curve(b), color='0.6', lw=1)
    if bs:
      s, r = mean_curve(bs)
      ax.plot(s, r, color='k', lw=2, label=f'real-env PPO ({seeds(len(bs))})')
    groups = sorted({(m.get('variant') or '', m['tuples']) for m in ms})
    styles = {v: ls for v, ls in zip(sorted({v for v, _ in groups}),
                                     ('--', ':', '-.', (0, (5, 1))) * 8)}
    for i, (variant, n) in enumerate(groups):
      runs = [m for m in ms if m['tuples'] == n
              and (m.get('variant') or '') == variant]
      ret = np.mean([m['mjx_return'] for m in runs])
      ax.axhline(ret, color=f'C{i}', ls=styles[variant],
                 label=f'{variant_name(variant)}, {n:,} tuples '
                 f'({seeds(len(runs))})')
      # Where the self-model's own real data ends, on the same axis.
      ax.plot(np.mean([m['real_tuples'] for m in runs]), ret, 'o',
              color=f'C{i}')
    ax.set_title(robot_name(robot, frame))
    # symlog: the start, where model-trained returns are met, and the
    # 1,000,000-step end both stay readable.
    ax.set_xscale('symlog', linthresh=1000)
    ax.set_xlim(left=0)
    ax.set_xticks([0, 1e3, 1e4, 1e5, 1e6])
    ax.set_xlabel('real env steps')
    ax.set_ylabel('MJX return')
    ax.legend(fontsize=7)
  fig.tight_layout()
  os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
  fig.savefig(path, dpi=100)
  plt.close(fig)
  return path


def provenance(models: list[dict], baselines: list[dict]) -> str:
  """Where the runs ran: one line per baseline file (its long and early
  runs) and one per robot, task and device of the model-trained runs.

  The factors are returns against real steps, so a CPU may run a
  configuration (the baseline's 16 envs are latency-bound); the table says
  so rather than hide it.
  """
  lines = []
  def what(d):  # 'ant/walk', 'ant (heading)/walk'
    return f'{robot_name(d["robot"], frame_of(d))}/{d["task"]}'
  def order(d):
    return d['robot'], *frame_rank(frame_of(d))
  for b in sorted(baselines, key=lambda b: (*order(b), b['task'], b['seed'])):
    where = f'long run on {b.get("device", "?")}'
    if b.get('early_curve'):
      where += f', early run on {b.get("early_device", b.get("device", "?"))}'
    lines.append(f'- baseline {what(b)} seed {b["seed"]}: {where}')
  runs = defaultdict(list)
  for m in models:
    runs[(*order(m), what(m), m.get('device', '?'))].append(
        (m.get('variant') or '', m['tuples'], m['seed']))
  for (*_, name, device), configs in sorted(runs.items()):
    listed = ', '.join(f'{f"{v} " if v else ""}{n:,} tuples seed {s}'
                       for v, n, s in sorted(configs))
    lines.append(f'- model-trained {name} on {device}: {listed}')
  return '\n'.join(lines)


def main(argv=None) -> dict[str, Any]:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('paths', nargs='+', help='JSON files or folders of them')
  p.add_argument('--out', default=None, help='markdown table file')
  p.add_argument('--json', default=None, help='rows and cells as JSON')
  p.add_argument('--plot', default=None, help='PNG of the baseline curves')
  args = p.parse_args(argv)
  models, baselines = load(args.paths)
  rows = factors(models, baselines)
  text, cells = table(rows)
  if models or baselines:
    text += '\n\n' + provenance(models, baselines)
  print(text)
  result = {'rows': rows, 'cells': cells, 'table': text,
            'num_models': len(models), 'num_baselines': len(baselines)}
  if args.out:
    with open(args.out, 'w') as f:
      f.write(text + '\n')
  if args.plot:
    result['plot'] = plot(models, baselines, args.plot)
  if args.json:
    with open(args.json, 'w') as f:
      json.dump(result, f, indent=1)
  return result


if __name__ == '__main__':
  main()
