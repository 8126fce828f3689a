"""CoViLLM: adaptive human-robot collaborative assembly.

The package reads like the method: ``perception`` (Algorithm 1, depth localization) →
``geometry`` (pixel + depth → robot base frame, the Eye2Hand transform) → ``grounding`` and
``planning`` (operator words → ordered plan, validated) → ``cell`` (execution on a robot).
``camera`` and ``robot`` hold the hardware interfaces; ``twin`` is the MuJoCo cell behind them.
"""

__version__ = "0.1.0"
