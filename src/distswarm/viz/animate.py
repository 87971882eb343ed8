"""Animations of recorded runs: ``distswarm animate FILE --out run.mp4|run.gif`` (issue 17,
item 1), from the saved file alone.

Every run kind draws its own frame: a swarm with its s-disk edges (edges born since the
frame before in green, lost in red, dashed) and the leader; a large run's position
snapshots; unicycles with their headings, trails and protected zones; the localization
track's belief and true cell; the navigation run's two paths; Vicsek's headings,
flocking's velocities and guidance's histogram. A run with more records than
``max_frames`` is decimated evenly (the first and last kept). Frames are drawn on a
:class:`matplotlib.figure.Figure` (no pyplot) and written by imageio: GIF through
Pillow, MP4 (H.264) through the ffmpeg that the ``imageio-ffmpeg`` wheel ships;
atomically (a temporary file beside the output, then a rename, with the user's umask).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._io import atomic_write
from ..errors import ParameterError
from .baselines import _bin_image, _headings

__all__ = ["FORMATS", "animate", "frame_count", "frame_indices"]

#: the file types :func:`animate` writes, by suffix
FORMATS = (".gif", ".mp4")


def frame_indices(count: int, max_frames: int) -> np.ndarray:
    """``max_frames`` (or fewer) record indices spread evenly over ``count`` records, the
    first and the last included.

    Parameters
    ----------
    count : int
        Records in the run.
    max_frames : int
        The most frames, >= 2.

    Returns
    -------
    ndarray of int
        Increasing record indices in ``[0, count)``: all of them when
        ``count <= max_frames``, else ``max_frames`` of them.
    """
    if count <= max_frames:
        return np.arange(count)
    return np.unique(np.linspace(0, count - 1, max_frames).round().astype(int))


def frame_count(res, max_frames: int = 200) -> int:
    """How many frames :func:`animate` draws of ``res`` with ``max_frames``.

    Parameters
    ----------
    res : RecordedRun
        The run.
    max_frames : int
        As :func:`animate`'s.

    Returns
    -------
    int
        The number of frames, ``min(records, max_frames)``.

    Raises
    ------
    ParameterError
        As :func:`animate`, for a run with nothing to draw.
    """
    return int(frame_indices(len(_scene(res).times), max_frames).size)


def _edges(x, s):
    from ..graphs.proximity import proximity_edges

    return proximity_edges(np.ascontiguousarray(x), s)


def _segments(ax, x, e, **kw):
    from matplotlib.collections import LineCollection

    if e.shape[0]:
        ax.add_collection(LineCollection(x[e], **kw))


def _keys(e, n):
    return set((e[:, 0] * n + e[:, 1]).tolist())


def _reset(ax):
    """Remove what the last frame drew, keeping the axes and their ticks (``ax.clear()``
    rebuilt every tick at every frame: most of a frame's time)."""
    for a in [*ax.collections, *ax.lines, *ax.patches, *ax.images, *ax.texts]:
        a.remove()
    if ax.legend_ is not None:
        ax.legend_.remove()


def _limits(ax, pts, pad=0.05):
    pts = pts.reshape(-1, 2)
    pts = pts[np.isfinite(pts).all(axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = max(float((hi - lo).max()), 1e-9)
    mid = 0.5 * (lo + hi)
    half = 0.5 * span * (1 + 2 * pad)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_aspect("equal")


class _Swarm:
    """A :class:`~distswarm.sim.SimulationResult`: agents, s-disk edges, born/lost edges."""

    def __init__(self, res):
        self.res = res
        self.times = res.times
        p = res.parameters
        self.s = p.get("s")
        self.leader = None
        try:
            beh = res.behavior()
            self.s = beh.s if self.s is None else self.s
            self.leader = getattr(beh, "leader", None)
        except Exception:  # a user's behaviour that does not rebuild: no leader, s recorded
            pass
        self.reference = None
        try:
            from ..sim.metrics import leader_reference

            self.reference = leader_reference(res)
        except Exception:  # a user's behaviour that does not rebuild
            pass

    def draw(self, ax, k, k_before):
        res, x = self.res, self.res.positions[k]
        n = x.shape[0]
        if self.s is not None:
            e = _edges(x, float(self.s))
            _segments(ax, x, e, colors="0.6", linewidths=0.8)
            if k_before is not None:
                was = _keys(_edges(res.positions[k_before], float(self.s)), n)
                now = _keys(e, n)
                born = np.array(sorted(now - was), dtype=np.int64)
                lost = np.array(sorted(was - now), dtype=np.int64)
                if born.size:
                    _segments(ax, x, np.column_stack(divmod(born, n)), colors="C2", linewidths=1.6)
                if lost.size:
                    _segments(
                        ax,
                        x,
                        np.column_stack(divmod(lost, n)),
                        colors="C3",
                        linewidths=1.2,
                        linestyles="dashed",
                    )
        ax.scatter(x[:, 0], x[:, 1], s=18, color="C0", zorder=3)
        if self.leader is not None:
            ax.scatter(*x[self.leader], s=60, color="C3", zorder=4, label="leader")
        if self.reference is not None:  # x_ℓ(0) + ∫ u_ref: where the reference has gone
            ref = self.reference[1]
            ax.plot(ref[:, 0], ref[:, 1], color="C3", lw=0.8, ls=":", alpha=0.6)
            ax.scatter(*ref[k], marker="x", s=60, color="C3", zorder=4, label="reference")
        if self.leader is not None:
            ax.legend(loc="upper right", fontsize=7)
        pts = res.positions.reshape(-1, 2)
        _limits(ax, pts if self.reference is None else np.concatenate([pts, ref]))
        return (
            f"t = {res.times[k]:.3g}   potential {res.potential[k]:.4g}   edges "
            f"{int(res.edge_count[k])}   min distance {res.min_distance[k]:.3g}"
        )


class _Large:
    def __init__(self, res):
        self.res = res
        self.times = np.asarray(res.position_steps, dtype=float)

    def draw(self, ax, k, k_before):
        x = self.res.positions[k]
        keep = np.random.default_rng(0).permutation(x.shape[0])[:50_000]
        ax.scatter(x[keep, 0], x[keep, 1], s=0.5, color="C0", linewidths=0)
        _limits(ax, self.res.positions[:, keep])
        return f"step {int(self.res.position_steps[k])}   n = {x.shape[0]:,} (≤ 50,000 drawn)"


class _Unicycles:
    def __init__(self, res):
        self.res = res
        self.times = res.times
        self.R = res.parameters.get("R_pz")

    def draw(self, ax, k, k_before):
        from matplotlib.patches import Arc, Circle

        from ._unicycle import frame_overlays

        P = self.res.poses
        xy = P[:, :, :2].reshape(-1, 2)
        span = float(np.ptp(xy[np.isfinite(xy).all(axis=1)], axis=0).max()) or 1.0
        L = 0.04 * span  # the heading arrows, to the run's scale (metres on the Robotarium)
        for i in range(P.shape[1]):
            ax.plot(P[: k + 1, i, 0], P[: k + 1, i, 1], lw=0.8, color=f"C{i % 10}")
            x, y, h = P[k, i]
            ax.arrow(x, y, L * np.cos(h), L * np.sin(h), width=0.12 * L, color=f"C{i % 10}")
            if self.R:
                ax.add_patch(Circle((x, y), self.R, fill=False, ls=":", color=f"C{i % 10}"))
        over = frame_overlays(self.res, k)
        for j, (x, y, r, a, b) in enumerate(over["arcs"]):
            ax.add_patch(
                Arc(
                    (x, y),
                    2 * r,
                    2 * r,
                    theta1=np.degrees(a),
                    theta2=np.degrees(b),
                    color="C3",
                    lw=3,
                    label="B_ep (eq. 3.11)" if j == 0 else None,
                )
            )
        for line in over["guard"]:
            ax.plot(line[:, 0], line[:, 1], color="C2", lw=1.2, ls="--", label="guard set C")
        if over["arcs"] or over["guard"]:
            ax.legend(loc="upper right", fontsize=7)
        _limits(ax, P[:, :, :2])
        return f"t = {self.res.times[k]:.3g}   min distance {self.res.min_distance[k]:.3g}"


class _Localization:
    def __init__(self, res):
        self.res = res
        self.times = res.times

    def draw(self, ax, k, k_before):
        if self.res.robots is not None and "robotarium" in self.res.parameters:
            return self._ring(ax, k)
        b = self.res.beliefs[k]
        cells = np.arange(b.size)
        ax.bar(cells, b, color="C0")
        q = int(self.res.cells[k + 1])
        ax.bar([q], [b[q]], color="C3", label="true cell")
        ax.set_ylim(0, 1)
        ax.set_xlabel("cell")
        ax.set_ylabel("belief δ_k (eq. 6.8)")
        ax.legend(fontsize=7)
        bump = "bump" if self.res.observations[k] else "no bump"
        return f"step {k + 1}: {bump}; PMAP cell {int(np.argmax(b))}, true cell {q}"

    def _ring(self, ax, k):
        """Every robot on the ring at step k + 1's end: green where its own filter's PMAP
        cell is its true cell, grey where not, a ring where it bumped; robot 0 outlined."""
        from matplotlib.patches import Circle

        cfg, rb = self.res.parameters["robotarium"], self.res.robots
        w = np.asarray(cfg["widths"], dtype=float)
        c = np.asarray(cfg["centre"], dtype=float)
        r_in = cfg["radius"] - 0.5 * cfg["thickness"]
        r_out = cfg["radius"] + 0.5 * cfg["thickness"]
        t = np.linspace(0, 2 * np.pi, 200)
        for rad in (r_in, r_out):
            ax.plot(c[0] + rad * np.cos(t), c[1] + rad * np.sin(t), color="0.6", lw=0.8)
        starts = np.concatenate([[0.0], np.cumsum(2 * np.pi * w / w.sum())])
        for j, a in enumerate(starts[:-1]):
            ax.plot(*(c[:, None] + np.outer([np.cos(a), np.sin(a)], [r_in, r_out])), color="0.6")
            mid = 0.5 * (a + starts[j + 1])
            ax.text(
                *(c + (r_out + 0.07) * np.array([np.cos(mid), np.sin(mid)])),
                str(j),
                ha="center",
                va="center",
                fontsize=7,
                color="0.4",
            )
        x = rb["positions"][k + 1]
        right = rb["beliefs"][k].argmax(axis=1) == rb["cells"][k + 1]
        bumped = rb["observations"][k].astype(bool)
        ax.scatter(x[right, 0], x[right, 1], s=40, color="C2", zorder=3, label="PMAP right")
        ax.scatter(x[~right, 0], x[~right, 1], s=40, color="0.5", zorder=3, label="PMAP wrong")
        for p in x[bumped]:
            ax.add_patch(Circle(p, 0.5 * cfg["bump_distance"], fill=False, color="C1", lw=0.8))
        ax.scatter(*x[0], s=110, facecolor="none", edgecolor="C3", zorder=4, label="robot 0")
        ax.set_aspect("equal")
        m = r_out + 0.15
        ax.set_xlim(c[0] - m, c[0] + m)
        ax.set_ylim(c[1] - m, c[1] + m)
        ax.legend(loc="upper right", fontsize=7)
        return (
            f"step {k + 1}: {int(bumped.sum())} of {bumped.size} robots bumped; "
            f"PMAP right for {int(right.sum())}"
        )


class _Navigation:
    def __init__(self, res):
        self.res = res
        self.times = res.times

    def draw(self, ax, k, k_before):
        r = self.res
        ax.plot(r.evader[: k + 1, 0], r.evader[: k + 1, 1], color="C0", label="evader")
        ax.plot(r.pursuer[: k + 1, 0], r.pursuer[: k + 1, 1], color="C3", label="pursuer")
        ax.scatter(*r.evader[k], color="C0", zorder=3)
        ax.scatter(*r.pursuer[k], color="C3", zorder=3)
        ax.legend(fontsize=7)
        _limits(ax, np.concatenate([r.evader, r.pursuer]))
        return f"t = {r.times[k]:.3g}"


class _Baseline:
    def __init__(self, res):
        self.res = res
        self.times = res.frame_times

    def draw(self, ax, k, k_before):
        r = self.res
        if r.system == "vicsek":
            _headings(ax, r.positions[k], r.heading[k], r.box)
            i = int(np.searchsorted(r.times, r.frame_times[k]))
            va = r.series["order"][min(i, r.times.size - 1)]
            return f"step {r.frame_times[k]:.0f}   v_a = {va:.3f}"
        if r.system == "flocking":
            q, v = r.positions[k], r.velocities[k]
            ax.quiver(q[:, 0], q[:, 1], v[:, 0], v[:, 1], angles="xy", color="C0", width=0.003)
            ax.scatter(q[:, 0], q[:, 1], s=8, color="C0")
            _limits(ax, r.positions)
            return (
                f"t = {r.frame_times[k]:.3g}   deviation energy "
                f"{r.series['deviation_energy'][k]:.3g}"
            )
        if r.system == "guidance":
            vmax = float(np.asarray(r.arrays["pi"]).max()) * 1.5
            _bin_image(ax, r, r.bins[k], vmax)
            b = r.bins[k][r.bins[k] >= 0]
            i = int(r.frame_times[k])
            return f"step {i}   distance to π {r.series['distance'][i]:.3f}   N = {b.size}"
        b = r.bins[k][r.bins[k] >= 0]
        m = int(r.parameters["cells"])
        h = np.bincount(b, minlength=m) / max(b.size, 1)
        ax.bar(np.arange(m), h, color="C0", label="swarm")
        ax.step(np.arange(m), r.arrays["pi"], where="mid", color="C3", label="π")
        ax.set_ylim(0, max(0.5, float(h.max())))
        ax.legend(fontsize=7)
        i = int(r.frame_times[k])
        return f"step {i}   distance to π {r.series['distance'][i]:.3f}"


def _scene(res):
    from ..records import RecordedRun

    if not isinstance(res, RecordedRun):
        raise ParameterError(f"not a recorded run: {type(res).__name__}")
    kind = type(res).__name__
    if kind == "SimulationResult":
        return _Swarm(res)
    if kind == "LargeRunResult":
        if res.positions is None or np.asarray(res.positions).shape[0] == 0:
            raise ParameterError("this large run kept no positions: nothing to animate")
        return _Large(res)
    if kind == "UnicycleResult":
        return _Unicycles(res)
    if kind == "LocalizationResult":
        return _Localization(res)
    if kind == "NavigationRun":
        return _Navigation(res)
    if kind == "BaselineRun":
        if res.positions is None and res.bins is None:
            raise ParameterError(f"this {res.system} run kept no frames: nothing to animate")
        return _Baseline(res)
    raise ParameterError(f"no animation for a run of kind {kind}")


def animate(
    res,
    path,
    *,
    fps: float = 10.0,
    max_frames: int = 200,
    dpi: int = 80,
    title: str | None = None,
    progress=None,
) -> Path:
    """Write an animation of a recorded run, from the run (or its file) alone.

    Parameters
    ----------
    res : RecordedRun
        Any run :func:`distswarm.load` opens.
    path : str or Path
        The output, ``.gif`` or ``.mp4``.
    fps : float, keyword-only
        Frames per second, > 0 (default 10).
    max_frames : int, keyword-only
        The most frames, >= 2: a longer run is decimated evenly (default 200).
    dpi : int, keyword-only
        Resolution of the 6 × 6 inch frame (default 80: 480 × 480 pixels).
    title : str, optional, keyword-only
        Above every frame (default the run's title).
    progress : callable, optional, keyword-only
        Called with the number of frames written so far.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ParameterError
        For another suffix, bad ``fps`` or ``max_frames``, or a run with nothing to
        draw (a large run or a baseline run that kept no positions).
    """
    from .._validate import check_int, check_positive
    from ..scenarios.recorded import run_title

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ParameterError(
            f"the animation must be one of {', '.join(FORMATS)}, got {path.name!r}"
        )
    fps = check_positive("fps", fps)
    max_frames = check_int("max_frames", max_frames, minimum=2)
    dpi = check_int("dpi", dpi, minimum=10)
    scene = _scene(res)
    idx = frame_indices(len(scene.times), max_frames)
    if title is None:
        try:
            title = run_title(res)
        except ParameterError:
            title = res.system
    fig = Figure(figsize=(6, 6), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()

    def frames():
        before = None
        for count, k in enumerate(idx):
            _reset(ax)
            caption = scene.draw(ax, int(k), before)
            ax.set_title(f"{title}\n{caption}", fontsize=8)
            canvas.draw()
            yield np.asarray(canvas.buffer_rgba())[..., :3].copy()
            before = int(k)
            if progress is not None:
                progress(count + 1)

    def write(tmp):
        if suffix == ".gif":
            import imageio.v3 as iio

            iio.imwrite(tmp, list(frames()), extension=".gif", duration=1000.0 / fps, loop=0)
            return
        import imageio_ffmpeg

        w, h = canvas.get_width_height()
        writer = imageio_ffmpeg.write_frames(
            tmp,
            (w, h),
            fps=fps,
            codec="libx264",
            pix_fmt_out="yuv420p",
            macro_block_size=16,
            ffmpeg_log_level="error",
            output_params=["-f", "mp4"],  # the temporary file's name has no .mp4
        )
        writer.send(None)
        try:
            for frame in frames():
                writer.send(np.ascontiguousarray(frame))
        finally:
            writer.close()

    atomic_write(path, write)
    return path
