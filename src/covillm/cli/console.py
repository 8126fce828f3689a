"""``covillm console``: the loop as a web page (the twin by default, or the real cell)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from covillm.cli.app import app
from covillm.config import load_config
from covillm.errors import InputError

_HELP = """Serve the collaborative loop as a web page: the live camera view with the numbered
overlay, a chat (words, questions asked back, answers), the plan card with Approve / Reject
(nothing moves before Approve), a soft E-STOP on every view (Robot.stop() at once; the run ends
"stopped" and keeps what it did), step progress with the twin's physics check, run history with
"re-plan this run", and a 3D view of the cell.

--twin (the default) serves the MuJoCo twin staged with --case/--product; --config cell.toml
serves the real cell (D435 + xArm 6). It binds 127.0.0.1; any other --host gets a token,
printed at start, without which every request gets 403.
"""


@app.command("console", help=_HELP)
def console_cmd(
    twin: Annotated[bool, typer.Option("--twin", help="Serve the MuJoCo twin (default).")] = False,
    config: Annotated[
        Path | None, typer.Option("--config", help="Cell TOML: serve the real cell.")
    ] = None,
    host: Annotated[str, typer.Option("--host", help="Interface to bind.")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", help="TCP port.", min=1, max=65535)] = 8080,
    case: Annotated[int, typer.Option("--case", help="Twin: Table 1 case (1-3).")] = 2,
    product: Annotated[int, typer.Option("--product", help="Twin: product of the case.")] = 1,
    seed: Annotated[int, typer.Option("--seed", help="Twin: layout seed of the first run.")] = 0,
    planner: Annotated[
        str | None, typer.Option("--planner", help="rules | local | openai | auto (config).")
    ] = None,
    runs: Annotated[Path, typer.Option("--runs", help="Folder that keeps every run.")] = Path(
        "runs"
    ),
) -> None:
    import uvicorn

    from covillm.console.app import create_app, needs_token, new_token
    from covillm.console.hub import Hub
    from covillm.console.session import ConsoleSession
    from covillm.planning.planner import make_planner

    if twin and config is not None:
        raise InputError("give --twin or --config, not both")
    out = Console()
    cfg = load_config(config)
    engine = make_planner(planner or ("rules" if config is None else None), cfg.planner)
    if config is None:
        from covillm.console.twin import twin_factory
        from covillm.products import get_product

        prod = get_product(case, product)
        factory = twin_factory(cfg, list(prod.parts), seed)
        what = f"the twin, {prod.label}: {', '.join(prod.parts)}"
    else:
        from covillm.console.real import real_factory

        factory = real_factory(cfg)
        what = f"the real cell ({config})"
    session = ConsoleSession(Hub(), factory, engine, cfg, runs)
    token = new_token() if needs_token(host) else None
    web = create_app(session, token)
    url = f"http://{host if ':' not in host else f'[{host}]'}:{port}/"
    out.print(f"[bold]CoViLLM console[/] serving {what}")
    if token is None:
        out.print(f"open {url}")
    else:
        out.print(f"bound to {host}: every request needs the token; open {url}?token={token}")
        out.print(f"token: {token}")
    uvicorn.run(web, host=host, port=port, log_level="warning", ws="websockets")


__all__ = ["console_cmd"]
