"""Session 61: per-run figures of the fall-cost runs on walker2d and humanoid
(h200_session61_fall*), one row per fit, PPO seeds in order S, 11, 12.
Run from benchmarks/results/transfer:
  python h200_session61_tables/per_run.py > h200_session61_tables/fall_per_run.md
"""
import glob, json

COLUMNS = [  # (header, value of one run, format)
    ('distance (m)', lambda d: d['distance'], '{:.3f}'),
    ('MJX steps', lambda d: d['eval']['policy']['length_mean'], '{:.0f}'),
    ('model steps', lambda d: d['eval']['model']['length_mean'], '{:.0f}'),
    ('model-predicted distance (m)', lambda d: d['model_predicted_distance'], '{:.2f}'),
    ('MJX return', lambda d: d['mjx_return'], '{:.1f}'),
    ('forecast', lambda d: d['model_predicted_return'], '{:.1f}'),
    ('gap (%)', lambda d: 100 * d['transfer_gap'], '{:.0f}'),
]
rows = {}
for p in glob.glob('h200_session61_fall*/transfer_*.json'):
  d = json.load(open(p))
  rows.setdefault((d['robot'], d['seed']), []).append(d)
print('| robot | fit | ' + ' | '.join(c[0] for c in COLUMNS) + ' | random policy (m) |')
print('|---|---|' + '---|' * len(COLUMNS) + '---|')
for (robot, seed), ds in sorted(rows.items()):
  ds.sort(key=lambda d: (d['ppo_seed'] != d['seed'], d['ppo_seed']))
  cells = [', '.join(fmt.format(f(d)) for d in ds) for _, f, fmt in COLUMNS]
  print(f'| {robot} | {seed} | ' + ' | '.join(cells) + f' | {ds[0]["random_distance"]:.2f} |')
