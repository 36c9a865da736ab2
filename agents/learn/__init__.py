"""Learned agents: Stable-Baselines3 training (``train``, the SB3 VecEnv over the native batch in ``vector``), the
agents' extractors and policies (``policies``) and action maps (``wrappers``), shipped agents without pickle
(``zoo``, ``safemodel``), learning curves (``curves``) and the pixel agent's DAgger distillation (``distill``).

Imports nothing itself: a module's ``from agents.learn import x`` must not pull in the others (and no import cycle).
"""
