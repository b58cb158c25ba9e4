"""zsl_jax: zero-shot learning on simulated robots, end to end in JAX.

A robot moves at random (``zsl_jax.data``), a recurrent self-model learns its
dynamics (``zsl_jax.selfmodel``), and PPO learns tasks inside the self-model
only (``zsl_jax.policy``); the policies are checked on the real MJX robot
(``zsl_jax.envs``).
"""

import os as _os

# In a source checkout, zsl_jax.envs is the top-level envs/ folder (the wheel
# and editable installs map it there, see pyproject.toml). When the checkout
# itself is first on sys.path (python -c or python -m from the repository
# root), this package is imported from the tree, which has no zsl_jax/envs:
# a finder then serves it from envs/ beside it, as the install would.
_here = _os.path.dirname(_os.path.abspath(__file__))
_tree_envs = _os.path.join(_os.path.dirname(_here), 'envs')
if (not _os.path.isdir(_os.path.join(_here, 'envs'))
    and _os.path.isfile(_os.path.join(_tree_envs, '__init__.py'))):
  import importlib.util as _util
  import sys as _sys

  class _TreeEnvsFinder:
    """Finds zsl_jax.envs in the checkout's envs/ (its modules follow)."""

    @staticmethod
    def find_spec(fullname, path=None, target=None):
      if fullname != 'zsl_jax.envs':
        return None
      return _util.spec_from_file_location(
          fullname, _os.path.join(_tree_envs, '__init__.py'),
          submodule_search_locations=[_tree_envs])

  if not any(getattr(f, '__name__', '') == '_TreeEnvsFinder'
             for f in _sys.meta_path):
    _sys.meta_path.append(_TreeEnvsFinder)

from zsl_jax import compat as _compat

# brax's trainers need jax.device_put_replicated (removed in jax 0.10).
_compat.install()

__version__ = '0.1.0'
