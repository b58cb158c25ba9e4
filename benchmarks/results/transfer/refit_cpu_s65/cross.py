"""Every policy of run.sh under both self-models: does the refit model know
the gaits it has now seen (PPO seed 1's, whose data it was given) and the
ones it has not (seeds 11 and 12 of the random-data fit), and do the
refit model's own policies do what it forecasts?

MJX from the transfer runs' starts (16 episodes, eval seed 0, 200 steps);
the forecast is the members' mean from the same starts (the transfer
records' "model predicted"); the replay is the model fed the real actions
(evaluate.replay_error); the disagreement is the members' along the
forecast, per counted step. Writes cross.json beside this file.

    python benchmarks/results/transfer/refit_cpu_s65/cross.py > cross.md
"""
import json
import os
import sys

from zsl_jax import selfmodel
from zsl_jax.policy.evaluate import evaluate

HERE = os.path.dirname(os.path.abspath(__file__))
M = os.environ.get('M', '/tmp/mb')
MODELS = {'random': '/tmp/hcw7/w/models/halfcheetah/ensemble_k3_s7',
          'refit': f'{M}/w/models/halfcheetah/ensemble_k3_s7'}
POLICIES = {f'{fit} fit, PPO seed {p}': f'{M}/pol_{tag}_s{p}'
            for fit, tag in (('random', 'p15'), ('refit', 'refit'))
            for p in (1, 11, 12)}


def main() -> None:
  models = {k: selfmodel.load(v) for k, v in MODELS.items()}
  rows = []
  for name, path in POLICIES.items():
    for mname, model in models.items():
      r = evaluate(path, 'halfcheetah', 'walk', episodes=16, seed=0,
                   self_model=model, random_floor=False)
      real, pred = r['policy']['return_mean'], r['model']['return_mean']
      v = r['replay']['forward_velocity']
      rows.append({'policy': name, 'model': mname,
                   'mjx_return': real, 'distance': r['policy']['distance_mean'],
                   'forecast': pred, 'gap': abs(pred - real) / abs(real),
                   'mjx_vel_x': v['real_mean'], 'replay_vel_x': v['replay_mean'],
                   'replay_mse_10': r['replay']['mse'].get('10'),
                   'disagreement': r['model']['disagreement_mean']})
      print(name, mname, f'{rows[-1]["gap"]:.3f}', file=sys.stderr)
  json.dump(rows, open(os.path.join(HERE, 'cross.json'), 'w'), indent=1)
  print('| policy | model | MJX distance (m) | MJX return | forecast | gap '
        '| replay vel_x / MJX | replay MSE at 10 steps | disagreement |')
  print('|---|---|---:|---:|---:|---:|---:|---:|---:|')
  for r in rows:
    print(f"| {r['policy']} | {r['model']} | {r['distance']:.2f} "
          f"| {r['mjx_return']:.1f} | {r['forecast']:.1f} | {100 * r['gap']:.0f} % "
          f"| {r['replay_vel_x'] / r['mjx_vel_x']:.2f} | {r['replay_mse_10']:.3f} "
          f"| {r['disagreement']:.3f} |")


if __name__ == '__main__':
  main()
