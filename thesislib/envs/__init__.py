"""Simulated environments of the thesis.

* :mod:`.striker_oneshot`  the MuJoCo one-shot striker, 2 and 5 links (chapter 3)

Gymnasium ids (registered on import of :mod:`thesislib.envs.gym_envs`):
``thesislib/StrikerOneShot2Link-v0`` and ``thesislib/StrikerOneShot5Link-v0``.
"""

from .striker_oneshot import PuckProperties, StrikerOneShot, TrialOutcome, joint_limits

__all__ = ["PuckProperties", "StrikerOneShot", "TrialOutcome", "joint_limits"]
