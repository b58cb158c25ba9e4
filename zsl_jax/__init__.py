"""zsl_jax: zero-shot learning on simulated robots, end to end in JAX.

A robot moves at random (``zsl_jax.data``), a recurrent self-model learns its
dynamics (``zsl_jax.selfmodel``), and PPO learns tasks inside the self-model
only (``zsl_jax.policy``); the policies are checked on the real MJX robot
(``zsl_jax.envs``).
"""

from zsl_jax import compat as _compat

# brax's trainers need jax.device_put_replicated (removed in jax 0.10).
_compat.install()

__version__ = '0.1.0'
