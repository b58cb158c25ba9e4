"""The runs both scripts of this folder read: every halfcheetah run of the
MOPO-style setting with a penalty (dataset starts, 20-step model episodes,
the members' mean, no re-anchoring), from the results folders below the
working directory (run from benchmarks/results/transfer)."""
import glob
import json


def mopo_runs():
  """Yields (path, record) per matching transfer JSON, in path order."""
  for f in sorted(glob.glob('**/transfer_halfcheetah_walk_*.json', recursive=True)):
    d = json.load(open(f))
    o = d.get('model_env_options', {})
    if (o.get('dataset_starts') != 1.0 or d['ppo_config'].get('episode_length') != 20
        or d.get('tiny') or o.get('member', 'mean') != 'mean'
        or not o.get('disagreement_penalty') or o.get('reanchor_every')):
      continue
    yield f, d
