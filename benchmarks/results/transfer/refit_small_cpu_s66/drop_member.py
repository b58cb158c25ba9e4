"""Writes a cached ensemble fit less one member, as transfer.py's cache.

Session 69 found that every halfcheetah fit of the loop whose policies
stood still had a member whose best epoch was 0. This builds the same
ensemble without one member, in a model folder transfer.py reads as its
own cached fit of K - 1 members (same data, so the same fingerprint), so
that PPO can be trained in it with the loop's flags and ``--members K-1``:

    python drop_member.py SRC_FIT_FOLDER MEMBER DST_MODEL_DIR
    python drop_member.py SRC_FIT_FOLDER last DST_MODEL_DIR

SRC_FIT_FOLDER is a transfer.py model folder (``.../ensemble_k3_s8``);
the result goes to DST_MODEL_DIR/ROBOT/ensemble_k{K-1}_s{seed}. Its
fit_record.json is the source's with the dropped member's entries taken
out, ``dropped_member`` and ``derived_from`` added and the validation
statistics of the whole ensemble (open loop, disagreement) removed, since
they described K members. ``last`` instead keeps all K members, each at
its last epoch's weights (the fit's final training state) rather than at
its best epoch on the validation monitor, in
DST_MODEL_DIR/ROBOT/ensemble_k{K}_s{seed}.
"""
import json
import os
import sys

from zsl_jax.selfmodel import EnsembleModel


def last_epoch(src: str, dst_root: str) -> str:
  """Every member at its last epoch: the fit's final ``params``."""
  from zsl_jax.selfmodel import checkpoints as ck
  from zsl_jax.selfmodel.ensemble import ensemble_initial_state
  from zsl_jax.selfmodel.model import SelfModelConfig
  from zsl_jax.selfmodel.training import FitConfig
  with open(os.path.join(src, 'fit_record.json')) as f:
    rec = json.load(f)
  mngr = ck.manager(src)
  try:
    step, record = ck.read_record(mngr)
    config = SelfModelConfig.from_dict(record['model_config'])
    k = int(record['num_members'])
    state = ck.restore_training(mngr, step, ensemble_initial_state(
        config, FitConfig.from_dict(record['fit_config']), k))
  finally:
    mngr.close()
  model = EnsembleModel(params=state['params'],
                        normalizer=state['normalizer'],
                        linear=state['linear'], config=config)
  dst = os.path.join(dst_root, config.robot,
                     os.path.basename(os.path.normpath(src)))
  model.save(dst)
  for key in ('open_loop', 'disagreement'):
    rec.pop(key, None)
  rec.update(path=dst, derived_from=src, params='last epoch',
             best_epoch=[int(rec['epochs_run']) - 1] * k,
             best_val_of_source=rec.pop('best_val', None))
  with open(os.path.join(dst, 'fit_record.json'), 'w') as f:
    json.dump(rec, f, indent=1)
  return dst


def main(src: str, drop: int, dst_root: str) -> str:
  with open(os.path.join(src, 'fit_record.json')) as f:
    rec = json.load(f)
  model = EnsembleModel.load(src)
  k = model.num_members
  keep = [i for i in range(k) if i != drop]
  if len(keep) != k - 1:
    raise IndexError(f'member {drop} of {k}')
  sub = EnsembleModel.from_members([model.member(i) for i in keep])
  name = os.path.basename(os.path.normpath(src)).replace(
      f'ensemble_k{k}_', f'ensemble_k{k - 1}_')
  dst = os.path.join(dst_root, rec['model_config']['robot'], name)
  sub.save(dst)
  for key in ('best_epoch', 'best_val'):
    if isinstance(rec.get(key), list):
      rec[key] = [rec[key][i] for i in keep]
  for key in ('open_loop', 'disagreement'):
    rec.pop(key, None)
  rec.update(path=dst, members=k - 1, dropped_member=drop, derived_from=src,
             kept_members=keep)
  with open(os.path.join(dst, 'fit_record.json'), 'w') as f:
    json.dump(rec, f, indent=1)
  return dst


if __name__ == '__main__':
  if sys.argv[2] == 'last':
    print(last_epoch(sys.argv[1], sys.argv[3]))
  else:
    print(main(sys.argv[1], int(sys.argv[2]), sys.argv[3]))
