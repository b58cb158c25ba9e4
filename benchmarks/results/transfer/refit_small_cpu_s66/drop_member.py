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
from zsl_jax.selfmodel.checkpoints import load_training_model


def _write(model: EnsembleModel, rec: dict, dst: str, **changes) -> str:
  """Saves ``model`` at ``dst`` with the source's fit record, less the
  whole-ensemble validation statistics and with ``changes``."""
  model.save(dst)
  for key in ('open_loop', 'disagreement'):
    rec.pop(key, None)
  rec.update(path=dst, **changes)
  with open(os.path.join(dst, 'fit_record.json'), 'w') as f:
    json.dump(rec, f, indent=1)
  return dst


def _record(src: str) -> dict:
  with open(os.path.join(src, 'fit_record.json')) as f:
    return json.load(f)


def last_epoch(src: str, dst_root: str) -> str:
  """Every member at its last epoch: the fit's final ``params``."""
  rec = _record(src)
  model = load_training_model(src, params='last')
  dst = os.path.join(dst_root, model.config.robot,
                     os.path.basename(os.path.normpath(src)))
  return _write(model, rec, dst, derived_from=src, params='last epoch',
                best_epoch=[int(rec['epochs_run']) - 1] * model.num_members,
                best_val_of_source=rec.pop('best_val', None))


def main(src: str, drop: int, dst_root: str) -> str:
  rec = _record(src)
  model = EnsembleModel.load(src)
  k = model.num_members
  keep = [i for i in range(k) if i != drop]
  if len(keep) != k - 1:
    raise IndexError(f'member {drop} of {k}')
  sub = EnsembleModel.from_members([model.member(i) for i in keep])
  name = os.path.basename(os.path.normpath(src)).replace(
      f'ensemble_k{k}_', f'ensemble_k{k - 1}_')
  for key in ('best_epoch', 'best_val'):
    if isinstance(rec.get(key), list):
      rec[key] = [rec[key][i] for i in keep]
  return _write(sub, rec, os.path.join(dst_root, sub.config.robot, name),
                members=k - 1, dropped_member=drop, derived_from=src,
                kept_members=keep)


if __name__ == '__main__':
  if sys.argv[2] == 'last':
    print(last_epoch(sys.argv[1], sys.argv[3]))
  else:
    print(main(sys.argv[1], int(sys.argv[2]), sys.argv[3]))
