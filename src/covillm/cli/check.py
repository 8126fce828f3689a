"""``covillm check``: the pre-flight of a cell, one line per item, non-zero if any fails."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from covillm.cli.app import app
from covillm.config import CellConfig, load_config

EXIT_CHECK_FAILED = 1


def run_checks(cfg: CellConfig, twin: bool = False, seed: int = 0) -> bool:
    """Print each item; True when all pass. ``twin``: the seed's twin cell (mount offset on)."""
    from covillm.cell.check import preflight

    if twin:
        from covillm.studies.calibration_twin import twin_cell

        with twin_cell(seed, cfg, target=False) as cell:
            items = preflight(cfg, cell.camera, cell.robot)
    else:
        from covillm.camera.realsense import RealSenseCamera
        from covillm.robot.factory import make_robot

        robot = make_robot(cfg)
        try:
            items = preflight(cfg, RealSenseCamera(cfg.camera), robot)
        finally:
            robot.disconnect()
    for item in items:
        print(item.line())
    return all(i.ok for i in items)


@app.command("check")
def check(
    config: Annotated[Path, typer.Option("--config", help="Cell TOML to check the cell against.")],
    twin: Annotated[bool, typer.Option("--twin", help="Check the MuJoCo twin instead.")] = False,
    seed: Annotated[int, typer.Option("--seed", help="Twin: the mount-offset seed.")] = 0,
) -> None:
    """Pre-flight: camera mode and intrinsics; arm reachable, enabled, error-free, its limits as
    configured; calibration present, under its residual limit and younger than the last camera
    mount change; board pose set, scan pose reachable; the extrinsic consistent on the board
    marker. One line per item; exit 1 if any fails, 2 on bad input."""
    if not run_checks(load_config(config), twin, seed):
        raise typer.Exit(EXIT_CHECK_FAILED)
