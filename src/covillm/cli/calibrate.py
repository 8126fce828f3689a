"""``covillm calibrate hand-eye | board | target``: bring up a cell's camera and board."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.table import Table

from covillm.cli.app import app
from covillm.config import load_config
from covillm.errors import InputError

if TYPE_CHECKING:
    from covillm.calibration.procedure import HandEyeRun

calibrate_app = typer.Typer(
    help="Bring up a cell: hand-eye calibration, the task board's pose, the printable target.",
    no_args_is_help=True,
)
app.add_typer(calibrate_app, name="calibrate")


def _table(console: Console, record: dict[str, Any]) -> None:
    table = Table(title=f"hand-eye over {record['n_poses']} poses (kept: {record['method']})")
    cols = ["method", "AX=XB (mm)", "AX=XB (°)", "reproj. (px)"]
    truth = "error" in record
    if truth:
        cols += ["error (mm)", "error (°)"]
    for c in cols:
        table.add_column(c)
    for name, m in record["methods"].items():
        if m["T_flange_camera"] is None:
            table.add_row(name, f"failed: {m['error']}")
            continue
        row = [name, f"{m['residual_mm']:.3f}", f"{m['residual_deg']:.3f}",
               f"{m['reprojection_px']:.3f}"]
        if truth:
            row += [f"{m['error_vs_truth']['mm']:.3f}", f"{m['error_vs_truth']['deg']:.3f}"]
        table.add_row(*row)
    console.print(table)
    if truth:
        console.print(f"nominal (uncalibrated) error: {record['nominal_error']['mm']:.2f} mm, "
                      f"{record['nominal_error']['deg']:.2f}°; kept estimate: "
                      f"{record['error']['mm']:.3f} mm, {record['error']['deg']:.3f}°")


def _save(run: HandEyeRun, record: dict[str, Any], out: Path, config: Path | None,
          console: Console) -> None:
    from covillm.calibration.report import write_report
    from covillm.calibration.results import extrinsic_values, update_toml, write_json

    write_json(out / "calibration.json", record)
    write_report(out / "report.png", run, record)
    toml = config if config is not None else out / "cell.toml"
    update_toml(toml, "extrinsic", extrinsic_values(run))
    console.print(f"wrote {out / 'calibration.json'}, {out / 'report.png'}; "
                  f"\\[extrinsic] in {toml}")


@calibrate_app.command("hand-eye")
def hand_eye(
    out: Annotated[Path, typer.Option("--out", help="Folder for calibration.json, report.png.")],
    config: Annotated[Path | None, typer.Option(
        "--config", help="Cell TOML; its [extrinsic] is updated (else OUT/cell.toml).")] = None,
    twin: Annotated[bool, typer.Option("--twin", help="Calibrate the MuJoCo twin.")] = False,
    seed: Annotated[int, typer.Option("--seed", help="Twin: mount offset, noise, plan.")] = 0,
    poses: Annotated[int, typer.Option("--poses", min=1, max=60, help="Poses to plan.")] = 15,
    manual: Annotated[bool, typer.Option(
        "--manual", help="Move the arm yourself (free-drive), Enter at each pose.")] = False,
    no_target: Annotated[bool, typer.Option(
        "--no-target", hidden=True, help="Twin: leave the target out (the refusal).")] = False,
    max_angle: Annotated[float, typer.Option(
        "--max-angle", min=0.0, max=45.0, help="Largest tilt and turn of the plan (°).")] = 30.0,
) -> None:
    """Eye-in-hand calibration of T_flange_camera with a ChArUco target (all five OpenCV methods,
    scored by AX = XB residual and reprojection; the best is refined jointly and kept).

    Put the target (covillm calibrate target) flat in view of the scan pose. The arm visits a
    planned set of poses around it (or you move it, --manual). Exit 2 on bad data: target not
    seen, too few poses, too little rotation, duplicate poses.
    """
    console = Console()
    cfg = load_config(config)
    if twin:
        if manual:
            raise InputError("--manual needs the real arm; the twin moves itself")
        from covillm.studies.calibration_twin import twin_hand_eye

        with console.status("calibrating the twin"):
            run, record = twin_hand_eye(seed, poses, cfg, target=not no_target,
                                        max_angle_deg=max_angle, progress=console.log)
    else:
        run, record = _real_hand_eye(cfg, poses, manual, max_angle, console)
    _table(console, record)
    _save(run, record, out, config, console)


def _real_hand_eye(cfg: Any, poses: int, manual: bool, max_angle: float,
                   console: Console) -> tuple[HandEyeRun, dict[str, Any]]:
    from covillm.calibration.procedure import hand_eye_auto, hand_eye_manual
    from covillm.calibration.results import calibration_record
    from covillm.camera.realsense import RealSenseCamera
    from covillm.robot.factory import make_robot

    robot = make_robot(cfg)
    camera = RealSenseCamera(cfg.camera)
    robot.connect()
    try:
        with camera:
            if manual:
                def ask(k: int) -> bool:
                    reply = typer.prompt(f"pose {k}: move the arm, Enter to capture, q to solve",
                                         default="", show_default=False)
                    return str(reply).strip().lower() != "q"

                run = hand_eye_manual(robot, camera, ask, progress=console.log)
            else:
                run = hand_eye_auto(robot, camera, cfg, poses, max_angle_deg=max_angle,
                                    progress=console.log)
    finally:
        robot.disconnect()
    return run, calibration_record(run, nominal=cfg.extrinsic.T_flange_camera)


def _points(text: str) -> list[list[float]]:
    try:
        pts = [[float(v) for v in p.split(",")] for p in text.split(";")]
    except ValueError:
        pts = []
    if len(pts) != 3 or any(len(p) != 3 for p in pts):
        raise InputError("--points takes three points 'x,y,z;x,y,z;x,y,z' in metres (base frame)")
    return pts


@calibrate_app.command("board")
def board(
    config: Annotated[Path, typer.Option("--config", help="Cell TOML; [board] is updated.")],
    twin: Annotated[bool, typer.Option("--twin", help="Measure the twin's board.")] = False,
    seed: Annotated[int, typer.Option("--seed", help="Twin: the same seed as hand-eye.")] = 0,
    views: Annotated[int, typer.Option("--views", min=1, max=20)] = 5,
    points: Annotated[str | None, typer.Option(
        "--points", help="Three taught points 'x,y,z;x,y,z;x,y,z' (m): plate origin corner, "
        "a point along +x, a point inside the plate; instead of the marker.")] = None,
    out: Annotated[Path | None, typer.Option("--out", help="Also write board.json here.")] = None,
) -> None:
    """The task board's pose in the base frame, from the marker on the plate (seen from a few
    poses with the calibrated extrinsic) or from three taught points. The slots follow."""
    from covillm.calibration.board_pose import plate_from_points
    from covillm.calibration.results import board_values, update_toml, write_json

    console = Console()
    cfg = load_config(config)
    record: dict[str, Any]
    if points is not None:
        T = plate_from_points(*_points(points))
        record = {"T_base_plate": T.tolist(), "source": "three taught points"}
    elif twin:
        from covillm.studies.calibration_twin import twin_board

        record = twin_board(seed, cfg, views, progress=console.log)
        T = np.asarray(record["T_base_plate"])
        e = record["error"]
        console.print(f"board pose error vs the twin's truth: {e['mm']:.3f} mm, "
                      f"{e['deg']:.3f}° (farthest plate corner {e['corner_mm']:.3f} mm); "
                      f"views agree within {record['spread_mm']:.3f} mm")
    else:
        from covillm.calibration.procedure import board_auto
        from covillm.camera.realsense import RealSenseCamera
        from covillm.robot.factory import make_robot

        robot = make_robot(cfg)
        robot.connect()
        try:
            with RealSenseCamera(cfg.camera) as camera:
                run = board_auto(robot, camera, cfg, views, progress=console.log)
        finally:
            robot.disconnect()
        T = run.T_base_plate
        record = {"T_base_plate": T.tolist(), "spread_mm": run.spread_m * 1000}
    update_toml(config, "board", board_values(T))
    if out is not None:
        write_json(out / "board.json", record)
    xyz = ", ".join(f"{v * 1000:.1f}" for v in T[:3, 3])
    console.print(f"plate origin ({xyz}) mm, yaw {np.degrees(np.arctan2(T[1, 0], T[0, 0])):.2f}°"
                  f"; \\[board] written to {config}")


@calibrate_app.command("target")
def target(
    out: Annotated[Path, typer.Option("--out", help="charuco.pdf or .png (true scale).")],
    board_marker: Annotated[bool, typer.Option(
        "--board-marker", help="The 4 x 4 marker for the task board instead.")] = False,
    dpi: Annotated[int, typer.Option("--dpi", min=150, max=1200)] = 600,
) -> None:
    """Write the ChArUco target to print at 100 % (measure one square after printing)."""
    from covillm.calibration.charuco import BOARD_MARKER, CALIBRATION_TARGET, write_target

    spec = BOARD_MARKER if board_marker else CALIBRATION_TARGET
    write_target(out, spec, dpi)
    w, h = spec.size_m
    Console().print(f"wrote {out}: {spec.squares_x} x {spec.squares_y} squares of "
                    f"{spec.square_m * 1000:.0f} mm ({w * 1000:.0f} x {h * 1000:.0f} mm), "
                    f"{spec.dictionary}, ids from {spec.first_id}")
