"""The hand-eye report picture: each method's scores, each view's reprojection error, and the
detected corners of one view."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from covillm.calibration.procedure import HandEyeRun


def write_report(path: Path, run: HandEyeRun, record: dict[str, Any]) -> Path:
    """A three-panel PNG: per-method scores (and errors vs truth when known), per-view RMS."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = [n for n, m in run.result.methods.items() if m.T_flange_camera is not None]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    reproj = [run.result.methods[n].reprojection_px for n in methods]
    res = [run.result.methods[n].residual_mm for n in methods]
    x = np.arange(len(methods))
    axes[0].bar(x - 0.2, reproj, 0.4, label="reprojection (px)")
    axes[0].bar(x + 0.2, res, 0.4, label="AX=XB residual (mm)")
    axes[0].set_xticks(x, methods, rotation=30)
    axes[0].set_title(f"methods (kept: {run.result.method})")
    axes[0].legend(fontsize=8)
    truth = [record["methods"][n].get("error_vs_truth") for n in methods]
    if all(t is not None for t in truth):
        axes[1].bar(x - 0.2, [t["mm"] for t in truth], 0.4, label="error (mm)")
        axes[1].bar(x + 0.2, [t["deg"] * 10 for t in truth], 0.4, label="error (0.1°)")
        axes[1].axhline(1.0, color="k", lw=0.8, ls="--")
        axes[1].set_xticks(x, methods, rotation=30)
        axes[1].set_title("error vs the twin's truth")
        axes[1].legend(fontsize=8)
    else:
        axes[1].axis("off")
        axes[1].text(0.05, 0.5, "no truth (real cell)\n" + "\n".join(
            f"{k}: {record[k]:.3f}" for k in ("residual_mm", "residual_deg", "reprojection_px")),
            fontsize=10)
    axes[2].bar(np.arange(1, len(run.result.per_view_px) + 1), run.result.per_view_px)
    axes[2].set_xlabel("view")
    axes[2].set_ylabel("RMS reprojection (px)")
    axes[2].set_title(f"{len(run.samples)} views")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return path
