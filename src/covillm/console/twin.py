"""The twin behind the console: a fresh staged cell per run, and its 3D view
(:class:`~covillm.twin.view.CellView`, rendered in the loop's thread)."""

from __future__ import annotations

from collections.abc import Sequence

from covillm.cell.twin_adapter import twin_loop_cell
from covillm.config import CellConfig
from covillm.console.session import CellFactory, CellHandle
from covillm.twin.view import CellView


def twin_factory(config: CellConfig, parts: Sequence[str], seed: int = 0) -> CellFactory:
    """Run ``n`` gets the twin staged with ``parts`` from seed ``seed + n``."""
    from covillm.twin.cell import TwinCell

    def make(n: int) -> CellHandle:
        twin = TwinCell(config, list(parts), seed + n)
        twin.robot.connect()
        view = CellView(twin.scene.model, twin.scene.data, size=(480, 360))

        def close() -> None:
            view.close()
            twin.close()

        return CellHandle(
            cell=twin_loop_cell(twin),
            robot=twin.robot,
            view3d=view.render,
            close=close,
            info={"parts": list(parts), "seed": seed + n},
            twin=twin,
        )

    return make
