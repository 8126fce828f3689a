"""Bringing up a cell: ChArUco detection, hand-eye calibration, the task board's pose.

Everything here talks to hardware only through the :class:`~covillm.camera.base.Camera` and
:class:`~covillm.robot.base.Robot` interfaces; the twin and the real cell run the same code.
"""
