"""The MuJoCo digital twin: the cell scene, the xArm 6 with its G2, the D435 and success checks.

Only the CLI and the benchmarks choose the twin as a backend; perception, grounding and planning
see it through the Camera and Robot interfaces.
"""

import os

# Headless rendering on the CPU unless the user chose a GL backend: must precede `import mujoco`.
os.environ.setdefault("MUJOCO_GL", "egl")

from covillm.twin.scene import TwinError, TwinScene, build_scene

__all__ = ["TwinError", "TwinScene", "build_scene"]
