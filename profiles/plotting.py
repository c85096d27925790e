"""Figures of velocity profiles, written deterministically and atomically (matplotlib, Agg)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Iterable

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (backend must be chosen first)

from .fileio import _temp, _umask  # noqa: E402
from .profile import VelocityProfile  # noqa: E402


def save_figure(fig: "plt.Figure", path: str | os.PathLike, dpi: int = 110) -> None:
    """Save a figure as PNG via a temporary file and a rename, then close it.

    The PNG carries no software or date metadata, so the same figure gives the same bytes.
    """
    path = Path(path)
    fd, tmp = _temp(path, tempfile.mkstemp, suffix=".png")
    os.close(fd)
    try:
        fig.savefig(tmp, format="png", dpi=dpi, metadata={"Software": None})
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private; the result is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    finally:
        plt.close(fig)


def profile_figure(profiles: Iterable[VelocityProfile], title: str = "") -> "plt.Figure":
    """Four panels (position [m], speed [m/s], acceleration [m/s^2], jerk [m/s^3]) against time [s].

    Jerk of profiles whose acceleration jumps (smoothness <= 1) is not drawn: on a grid it is a
    train of impulses whose height depends on the step, not a property of the motion.
    """
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    panels = (("x", "position [m]"), ("v", "speed [m/s]"), ("a", "acceleration [m/s$^2$]"), ("j", "jerk [m/s$^3$]"))
    for prof in profiles:
        for ax, (key, label) in zip(axes, panels):
            if key == "j" and prof.smoothness is not None and prof.smoothness < 2:
                continue
            if key == "a" and prof.smoothness is not None and prof.smoothness < 1:
                continue
            ax.plot(prof.t, getattr(prof, key), label=prof.name or None, linewidth=1.2)
            ax.set_ylabel(label)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(loc="lower right")
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title(title or "Lead velocity profile")
    fig.tight_layout()
    return fig
