"""The validation flows of the SDPD solver: each runs one small system and measures what the
model predicts (viscosity, sound speed, temperatures, wall flows, the acoustic time-step limit).

- `channel`: flow between two walls, Couette and Poiseuille (`run_channel`), in three parts:
  its set-up (`channel_setup`), its sampling callbacks (`channel_sampling`) and the typed
  analyses of the samples (`channel_analysis`).
- `periodic`: reverse Poiseuille flow, a standing sound wave, equipartition and a time-step scan
  in periodic boxes.

`microrobot-sdpd validate` runs them at full size; the tests run them small.
"""

from .channel import ChannelFlow, ChannelResult, channel_flow, run_channel, setup_channel
from .periodic import run_equipartition, run_reverse_poiseuille, run_sound_wave, run_stability_scan

__all__ = [
    "ChannelFlow",
    "ChannelResult",
    "channel_flow",
    "run_channel",
    "setup_channel",
    "run_equipartition",
    "run_reverse_poiseuille",
    "run_sound_wave",
    "run_stability_scan",
]
