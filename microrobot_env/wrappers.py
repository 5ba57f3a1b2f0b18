"""Former home of the noise wrappers, kept so that code importing from here keeps working.

The three noises, their draws and their wrappers live in :mod:`microrobot_env.noise`; import
them from there. Importing this module warns (``DeprecationWarning``) and gives the same objects.
"""

import warnings

from microrobot_env.noise import DecisionNoise, MotilityNoise, SensingNoise, noisy_decision

__all__ = ["DecisionNoise", "MotilityNoise", "SensingNoise", "noisy_decision"]

warnings.warn(
    "microrobot_env.wrappers is deprecated: import DecisionNoise, SensingNoise, MotilityNoise and "
    "noisy_decision from microrobot_env.noise",
    DeprecationWarning,
    stacklevel=2,
)
