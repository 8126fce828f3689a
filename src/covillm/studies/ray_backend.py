"""Table 2 trials as Ray tasks: the same :func:`~covillm.studies.sweep.run_spec` on a local Ray
or an existing cluster (``pip install 'covillm[ray]'``; Ray is imported only here).

``address="local"`` starts a private Ray on this machine with ``workers`` CPUs (all when
``workers`` <= 1) and shuts it down afterwards. Any other address (``auto``,
``ray://head:10001``, ``head:6379``) joins that cluster; the ``covillm`` package is shipped to its
workers (``runtime_env.py_modules``), which need the project's dependencies installed.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from covillm.errors import InputError

if TYPE_CHECKING:
    from covillm.studies.sweep import TrialSpec

LOCAL_OBJECT_STORE_BYTES = 256 * 1024**2
"""A local Ray's object store: trial results are a few kB each."""


def run_ray(
    pending: Sequence[TrialSpec],
    address: str,
    finished: Callable[[TrialSpec, dict[str, Any]], None],
    workers: int = 1,
) -> None:
    try:
        import ray
    except ImportError:
        raise InputError("--ray needs Ray: pip install 'covillm[ray]' (ray==2.60.0)") from None
    import covillm
    from covillm.studies.sweep import run_spec

    if address == "local":
        ray.init(num_cpus=workers if workers > 1 else None, include_dashboard=False,
                 log_to_driver=False, configure_logging=False,
                 object_store_memory=LOCAL_OBJECT_STORE_BYTES)
    else:
        try:
            ray.init(address=address, log_to_driver=False, configure_logging=False,
                     runtime_env={"py_modules": [str(Path(covillm.__file__).parent)]})
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise InputError(f"cannot join the Ray cluster at {address}: {exc}") from exc
    try:
        task = ray.remote(num_cpus=1)(run_spec)
        refs = {task.remote(spec): spec for spec in pending}
        while refs:
            ready, _ = ray.wait(list(refs), num_returns=1)
            for ref in ready:
                finished(refs.pop(ref), ray.get(ref))
    finally:
        ray.shutdown()
