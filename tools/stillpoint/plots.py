"""Plots for trajectories and errors. Each function draws into a matplotlib Axes it is given; the
caller chooses the figure, its layout and the backend."""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection

from stillpoint.core.evaluation import Metric

PLANES = {"xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def plot_trajectories(
    ax: Axes,
    reference_xyz: np.ndarray,
    estimate_xyz: np.ndarray,
    plane: str = "xy",
    labels: tuple[str, str] = ("ground truth", "estimate"),
) -> None:
    """Reference (dashed grey) and estimate (blue) projected on `plane`, equal axis scales."""
    a, b = PLANES[plane]
    ax.plot(reference_xyz[:, a], reference_xyz[:, b], "--", color="0.5", label=labels[0])
    ax.plot(estimate_xyz[:, a], estimate_xyz[:, b], "-", color="tab:blue", label=labels[1])
    ax.plot(reference_xyz[0, a], reference_xyz[0, b], "o", color="0.3", markersize=4)
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize="small")


def plot_colored_trajectory(
    ax: Axes,
    xyz: np.ndarray,
    errors: np.ndarray,
    plane: str = "xy",
    unit: str = "m",
    reference_xyz: np.ndarray | None = None,
) -> None:
    """The trajectory coloured by a per-pose error, with a colour bar."""
    a, b = PLANES[plane]
    if reference_xyz is not None:
        ax.plot(
            reference_xyz[:, a], reference_xyz[:, b], "--", color="0.6", linewidth=1, label="ground truth"
        )
        ax.legend(loc="best", fontsize="small")
    points = xyz[:, [a, b]].reshape(-1, 1, 2)
    segments = np.concatenate([points[:-1], points[1:]], axis=1)
    lines = LineCollection(segments, cmap="jet", linewidth=2)
    lines.set_array(errors[:-1])
    ax.add_collection(lines)
    ax.autoscale_view()
    ax.figure.colorbar(lines, ax=ax, label=f"APE [{unit}]" if unit else "APE")
    ax.set_xlabel(f"{plane[0]} [m]")
    ax.set_ylabel(f"{plane[1]} [m]")
    ax.set_aspect("equal", adjustable="datalim")


def plot_error_over_time(ax: Axes, metric: Metric, title: str) -> None:
    """Errors against time with rmse, mean and median marked."""
    ax.plot(metric.times, metric.errors, color="tab:blue", linewidth=1, label=metric.name)
    for stat, style in (("rmse", "-"), ("mean", "--"), ("median", ":")):
        ax.axhline(
            metric.stats[stat],
            linestyle=style,
            color="tab:red",
            linewidth=1,
            label=f"{stat} {metric.stats[stat]:.4g}",
        )
    ax.set_xlabel("time [s]")
    ax.set_ylabel(f"{metric.name} [{metric.unit}]" if metric.unit else metric.name)
    ax.set_title(title)
    ax.legend(loc="upper right", fontsize="small")
