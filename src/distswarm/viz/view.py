"""What the browser viewer shows of a recorded run (issue 17, item 2): its frames, metrics
and events, from the file alone, packed for the page.

:func:`scene` turns any run :func:`distswarm.load` opens into a :class:`Scene`: a
``"points"`` scene (agents in the plane, F frames of n positions, with speeds and
headings where the run has them, the s-disk radius where the run's graph is one) or a
``"bars"`` scene (a distribution over cells per frame: the localization belief, a
track-guidance histogram). The page gets the scene's :meth:`Scene.meta` as JSON and its
frames as little-endian float32 blocks (:meth:`Scene.frames`), a frame's block being its
positions (n × 2), then each per-agent field in ``meta["fields"]``; so a served page
pages through a large file and never holds it whole. :func:`export_page` writes one
self-contained HTML page with the data embedded (:mod:`distswarm.viz.server` serves it).

Nothing here imports matplotlib: the page draws.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .._io import write_text
from ..errors import ParameterError
from ..sim.metrics import leader_reference
from ._unicycle import frame_overlays

__all__ = ["Scene", "export_page", "page_html", "scene"]

#: The viewer's own files, shipped in the package (``static/``); uPlot is vendored (MIT).
ASSETS = ("viewer.js", "viewer.css", "uPlot.iife.min.js", "uPlot.min.css")

#: What the page may load: its own inline scripts and styles, data from where it came
#: (the server; nothing for a file:// page), no other origin.
CSP = (
    "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
    "img-src data:; connect-src 'self'"
)

#: Largest frame block sent at once (bytes): the page pages by chunks of this size.
CHUNK_BYTES = 1 << 22


@dataclass
class Scene:
    """A run as the viewer draws it.

    Parameters
    ----------
    mode : str
        ``"points"`` or ``"bars"``.
    title, system, kind : str
        The run's title, its system and its record kind.
    times : ndarray (F,)
        The time (or step) of each frame.
    positions : ndarray (F, n, 2) or None
        ``"points"``: the agents' positions. ``"bars"``: None.
    values : ndarray (F, m) or None
        ``"bars"``: the distribution drawn per frame.
    fields : dict
        Per-agent fields per frame, name -> (F, n) array (``speed``, ``heading``), or for
        bars ``marker`` (F, 1): the highlighted cell.
    s : float or None
        The s-disk radius: edges ``‖x_i − x_j‖ <= s`` are drawn (None: no graph).
    zone : float or None
        A protected-zone radius drawn around each agent.
    roles : dict
        Role name -> agent indices (``leader``, ``evader``, ``pursuer``).
    shapes : list of dict
        Static shapes: ``{"type": "rect", "x", "y", "w", "h"}``, ``{"type": "circle",
        "x", "y", "r"}``, ``{"type": "path", "points"}``.
    reference : list or None
        Bars: a reference distribution (π) drawn as a step line.
    metrics : dict
        Name -> ``{"t": [...], "y": [...]}``: plotted under the frame.
    events : list of dict
        ``{"t", "frame", "kind", "i", "j", "message", "source"}``: ``source`` is
        ``"file"`` (the run's own events) or ``"derived"`` (read off a record:
        avoidance switching on or off, a bump).
    box : float
        The side of the periodic box the agents move in: the view is that square
        (0: none, the view fits the positions and shapes).
    trails : bool
        Draw each agent's path up to the frame shown (the positions of every frame go
        in :meth:`meta`).
    strict : bool
        Edges ``‖x_i − x_j‖ < s`` instead (flocking's r-disk neighbours).
    speed_label : str
        What the page calls the ``speed`` field (``"speed between records"`` where it
        is a finite difference).
    missing : str or None
        Why there is nothing to draw (a run that kept no positions): the page says it.
    overlays : list or None
        Per frame, ``{"arcs": [[x, y, r, start, end], ...], "lines": [[[x, y], ...]],
        "points": [[x, y, label], ...]}`` (each key optional): a unicycle run's B_ep arcs
        and guard set (:mod:`distswarm.viz._unicycle`), a leader's reference point
        (:func:`distswarm.sim.metrics.leader_reference`).
    """

    mode: str
    title: str
    system: str
    kind: str
    times: np.ndarray
    positions: np.ndarray | None = None
    values: np.ndarray | None = None
    fields: dict = field(default_factory=dict)
    s: float | None = None
    zone: float | None = None
    roles: dict = field(default_factory=dict)
    shapes: list = field(default_factory=list)
    reference: list | None = None
    metrics: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    box: float = 0.0
    trails: bool = False
    strict: bool = False
    speed_label: str = "speed"
    missing: str | None = None
    overlays: list | None = None

    @property
    def frame_count(self) -> int:
        """Frames to draw: ``F``, or 0 when there is nothing to draw (``missing``)."""
        return 0 if self.missing else int(self.times.size)

    @property
    def width(self) -> int:
        """Agents (points) or cells (bars) per frame."""
        if self.missing:
            return 0
        return int((self.positions if self.mode == "points" else self.values).shape[1])

    @property
    def block(self) -> int:
        """Float32 values per frame."""
        base = 2 if self.mode == "points" else 1
        return self.width * base + sum(int(a.shape[1]) for a in self.fields.values())

    def bounds(self) -> list[float]:
        """``[x0, x1, y0, y1]`` over every frame and shape (bars: the cells and [0, 1]).

        Returns
        -------
        list of float
            The view's limits: points, those of the positions and shapes padded by
            5 % of the larger side and the zone radius (the box, if there is one);
            bars, ``[-0.5, m - 0.5, 0, 1.05 × the tallest bar or reference]``.
        """
        if self.missing:
            return [0.0, 1.0, 0.0, 1.0]
        if self.mode == "bars":
            top = float(np.nanmax(self.values)) if self.values.size else 1.0
            if self.reference is not None:
                top = max(top, float(np.max(self.reference)))
            return [-0.5, self.width - 0.5, 0.0, max(top, 1e-12) * 1.05]
        if self.box:
            return [0.0, self.box, 0.0, self.box]
        p = self.positions.reshape(-1, 2)
        p = p[np.isfinite(p).all(axis=1)]
        lo, hi = (p.min(axis=0), p.max(axis=0)) if p.size else (np.zeros(2), np.ones(2))
        for sh in self.shapes:
            if sh["type"] == "path":
                q = np.asarray(sh["points"], dtype=float)
                lo, hi = np.minimum(lo, q.min(axis=0)), np.maximum(hi, q.max(axis=0))
                continue
            r = sh.get("r", 0.0)
            lo = np.minimum(lo, [sh["x"] - r, sh["y"] - r])
            hi = np.maximum(hi, [sh["x"] + sh.get("w", r), sh["y"] + sh.get("h", r)])
        pad = 0.05 * max(float((hi - lo).max()), 1e-9) + (self.zone or 0.0)
        return [float(lo[0] - pad), float(hi[0] + pad), float(lo[1] - pad), float(hi[1] + pad)]

    def chunk(self) -> int:
        """Frames per page request (at least 1).

        Returns
        -------
        int
            The most frames whose float32 blocks fit in ``CHUNK_BYTES``, at most
            the frame count and at least 1.
        """
        return max(1, min(self.frame_count, CHUNK_BYTES // max(4 * self.block, 1)))

    def meta(self, frames: np.ndarray | None = None) -> dict:
        """The JSON the page reads first: everything but the frames.

        Parameters
        ----------
        frames : ndarray of int, optional
            The frame indices kept (an exported page may keep fewer): event frames and
            times refer to them.

        Returns
        -------
        dict
            JSON-ready (NaN aside: see ``clean_json``): ``format``
            (``"distswarm-view/1"``), the scene's fields, ``frames`` (the count kept),
            ``width``, ``block``, ``fields`` as ``[name, columns]`` pairs, the kept
            ``times``, ``chunk``, ``bounds``, each event with its ``frame`` among the
            kept ones, and ``trails`` and ``overlays`` of the kept frames.
        """
        keep = np.arange(self.frame_count) if frames is None else np.asarray(frames)
        times = self.times[keep] if self.frame_count else np.zeros(0)
        events = []
        for e in self.events:
            at = e["t"] - 1e-12 * max(1.0, abs(e["t"]))  # the first frame at or after it
            k = int(np.searchsorted(times, at)) if times.size else 0
            events.append(dict(e, frame=min(k, max(times.size - 1, 0))))
        trails = None
        if self.trails and self.mode == "points" and not self.missing:
            trails = np.round(self.positions[keep], 6).tolist()
        return {
            "format": "distswarm-view/1",
            "mode": self.mode,
            "title": self.title,
            "system": self.system,
            "kind": self.kind,
            "frames": int(times.size),
            "width": self.width,
            "block": self.block,
            "fields": [[k, int(a.shape[1])] for k, a in self.fields.items()],
            "times": [float(t) for t in times],
            "chunk": self.chunk(),
            "s": self.s,
            "strict": self.strict,
            "zone": self.zone,
            "box": self.box,
            "roles": {k: [int(i) for i in v] for k, v in self.roles.items()},
            "shapes": self.shapes,
            "reference": self.reference,
            "bounds": self.bounds(),
            "metrics": self.metrics,
            "events": events,
            "trails": trails,
            "overlays": None if self.overlays is None else [self.overlays[int(k)] for k in keep],
            "speed_label": self.speed_label,
            "missing": self.missing,
        }

    def frames(self, start: int, count: int, keep: np.ndarray | None = None) -> bytes:
        """Frames ``start .. start + count − 1`` (of ``keep``, default all) as float32 bytes.

        Parameters
        ----------
        start : int
            The first frame, in ``[0, F)`` (F the frames, or ``len(keep)``).
        count : int
            The most frames, >= 1; fewer are sent where the run ends.
        keep : ndarray of int, optional
            The frame indices kept (an exported page may keep fewer); ``start`` and
            ``count`` count among them (default None: every frame).

        Returns
        -------
        bytes
            Little-endian float32, frame after frame: a frame's positions (n × 2, or
            the m bar values), then each per-agent field in ``fields``' order.

        Raises
        ------
        ParameterError
            For a range outside the frames.
        """
        F = self.frame_count if keep is None else len(keep)
        if not (0 <= start < F and count >= 1):
            raise ParameterError(f"frames start={start} count={count}: the run has {F} frames")
        idx = np.arange(start, min(start + count, F))
        if keep is not None:
            idx = np.asarray(keep)[idx]
        main = self.positions if self.mode == "points" else self.values
        parts = [np.asarray(main[idx], dtype="<f4").reshape(idx.size, -1)]
        parts += [
            np.asarray(a[idx], dtype="<f4").reshape(idx.size, -1) for a in self.fields.values()
        ]
        return np.ascontiguousarray(np.concatenate(parts, axis=1)).tobytes()


def clean_json(x):
    """``x`` with NaN and infinities as None: JSON the page's ``JSON.parse`` reads."""
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: clean_json(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [clean_json(v) for v in x]
    if isinstance(x, np.integer):
        return int(x)
    return x


def json_for_script(obj) -> str:
    """``obj`` as JSON safe inside a ``<script>`` element: no NaN, and ``<``, ``>``, ``&``
    escaped (``\\u003c``...), so no ``</script>`` or ``<!--`` in a title, a message or
    a file name can end the element or change how the page is parsed."""
    text = json.dumps(clean_json(obj), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _series(t, y) -> dict:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    return {"t": t.tolist(), "y": [None if not math.isfinite(v) else float(v) for v in y]}


def _file_events(res) -> list[dict]:
    return [
        {
            "t": float(e.time),
            "kind": str(e.kind.value if hasattr(e.kind, "value") else e.kind),
            "i": int(e.i),
            "j": int(e.j),
            "message": e.message,
            "source": "file",
        }
        for e in res.events
    ]


def _step_speed(times, x):
    """Each agent's speed between a frame and the next (the last frame: the one before)."""
    F = x.shape[0]
    if F < 2:
        return np.zeros(x.shape[:2])
    v = np.linalg.norm(np.diff(x, axis=0), axis=2) / np.maximum(np.diff(times), 1e-300)[:, None]
    return np.vstack([v, v[-1:]])


def _title(res) -> str:
    from ..scenarios.recorded import run_title

    try:
        return run_title(res)
    except ParameterError:
        return str(res.system)


def _swarm(res) -> Scene:
    x = np.asarray(res.positions, dtype=float)
    t = np.asarray(res.times, dtype=float)
    s = res.parameters.get("s")
    roles, shapes, overlays = {}, [], None
    try:
        beh = res.behavior()
    except Exception:  # a user's behaviour that does not rebuild: no leader, s as recorded
        beh = None
    if beh is not None:
        s = beh.s if s is None else s
        leader = getattr(beh, "leader", None)
        if leader is not None:
            roles["leader"] = np.atleast_1d(leader).tolist()
        ref = leader_reference(res, beh)
        if ref is not None:  # the reference's path, and where it is at each frame (§5.3)
            path = ref[1][np.unique(np.linspace(0, len(t) - 1, 2000).round().astype(int))]
            shapes.append({"type": "path", "points": np.round(path, 6).tolist()})
            overlays = [{"points": [[float(p[0]), float(p[1]), "reference"]]} for p in ref[1]]
    metrics = {
        "potential (eq. 4.8)": _series(t, res.potential),
        "edges": _series(t, res.edge_count),
        "connected": _series(t, np.asarray(res.connected, dtype=float)),
        "min distance": _series(t, res.min_distance),
        "max speed": _series(t, res.max_speed),
    }
    for name in ("edges_born", "edges_lost", "collisions"):
        a = getattr(res, name, None)
        if a is not None:
            metrics[name.replace("_", " ")] = _series(t, a)
    return Scene(
        "points",
        _title(res),
        res.system,
        "swarm",
        t,
        positions=x,
        fields={"speed": _step_speed(t, x)},
        s=None if s is None else float(s),
        roles=roles,
        shapes=shapes,
        metrics=metrics,
        events=_file_events(res),
        speed_label="speed between records",
        overlays=overlays,
    )


def _large(res) -> Scene:
    t = np.asarray(res.times, dtype=float)
    metrics = {k: _series(t, v) for k, v in res.metrics.items()}
    comp = np.asarray(res.components, dtype=float)
    if (comp >= 0).any():
        metrics["components"] = _series(t[comp >= 0], comp[comp >= 0])
    s = res.parameters.get("s")
    common = dict(metrics=metrics, s=None if s is None else float(s))
    x = None if res.positions is None else np.asarray(res.positions, dtype=float)
    if x is None or x.shape[0] == 0:
        return Scene(
            "points",
            _title(res),
            res.system,
            "large",
            np.zeros(0),
            missing="this large run kept no positions (a summary-only run): its metrics "
            "are below, but there is no frame to draw; distswarm run large --positions-every K "
            "keeps snapshots",
            **common,
        )
    steps = np.asarray(res.position_steps, dtype=float)
    dt = float(res.parameters.get("dt", 1.0) or 1.0)
    ts = steps * dt
    return Scene(
        "points",
        _title(res),
        res.system,
        "large",
        ts,
        positions=x,
        fields={"speed": _step_speed(ts, x)},
        speed_label="speed between snapshots",
        **common,
    )


def _unicycles(res) -> Scene:
    P = np.asarray(res.poses, dtype=float)
    t = np.asarray(res.times, dtype=float)
    events = _file_events(res)
    nu = res.info.get("nu")
    if nu is not None:
        nu = np.asarray(nu, dtype=float)
        for i in range(nu.shape[1]):
            known = np.flatnonzero(np.isfinite(nu[:, i]))  # the last record has no input
            on = np.zeros(t.size, dtype=bool)
            on[known] = nu[known, i] > 0.5
            flips = known[1:][on[known[1:]] != on[known[:-1]]]
            if known.size and on[known[0]]:
                flips = np.concatenate([[known[0]], flips])
            for k in flips:
                events.append(
                    {
                        "t": float(t[k]),
                        "kind": "avoidance_on" if on[k] else "avoidance_off",
                        "i": int(i),
                        "j": -1,
                        "message": f"agent {i} {'starts' if on[k] else 'stops'} avoiding "
                        "(ν, eq. 3.10)",
                        "source": "derived",
                    }
                )
        events.sort(key=lambda e: e["t"])
    speed = np.nan_to_num(np.asarray(res.speed, dtype=float))
    metrics = {"min distance": _series(t, res.min_distance)}
    for i in range(P.shape[1]):
        metrics[f"speed {i}"] = _series(t, res.speed[:, i])
    roles = {"evader": [0], "pursuer": [1]} if res.system == "pursuit" else {}
    R = res.parameters.get("R_pz")
    overlays = []
    for k in range(t.size):
        o = frame_overlays(res, k)
        overlays.append(
            {
                "arcs": [[round(float(v), 6) for v in a] for a in o["arcs"]],
                "lines": [np.round(g, 6).tolist() for g in o["guard"]],
            }
        )
    return Scene(
        "points",
        _title(res),
        res.system,
        "unicycles",
        t,
        positions=P[:, :, :2],
        fields={"speed": speed, "heading": P[:, :, 2]},
        zone=None if R is None else float(R),
        roles=roles,
        metrics=metrics,
        events=events,
        trails=True,
        overlays=overlays,
    )


def _navigation(res) -> Scene:
    t = np.asarray(res.times, dtype=float)
    x = np.stack([res.evader, res.pursuer], axis=1).astype(float)
    p = res.parameters
    shapes = []
    if "target_center" in p:  # the target set T and the goal q_G (§3.5)
        c = p["target_center"]
        shapes.append(
            {"type": "circle", "x": c[0], "y": c[1], "r": float(p["target_radius"]), "label": "T"}
        )
    if "q_G" in p:
        q = p["q_G"]
        shapes.append({"type": "circle", "x": q[0], "y": q[1], "r": 0.0, "label": "q_G"})
    gap = np.linalg.norm(res.evader - res.pursuer, axis=1)
    return Scene(
        "points",
        _title(res),
        res.system,
        "navigation",
        t,
        positions=x,
        fields={"speed": _step_speed(t, x)},
        roles={"evader": [0], "pursuer": [1]},
        shapes=shapes,
        metrics={"evader-pursuer distance": _series(t, gap)},
        events=_file_events(res),
        trails=True,
        speed_label="speed between records",
    )


def _localization(res) -> Scene:
    b = np.asarray(res.beliefs, dtype=float)
    steps = np.arange(1, b.shape[0] + 1, dtype=float)
    true = np.asarray(res.cells[1:], dtype=int)
    events = [
        {
            "t": float(k),
            "kind": "bump",
            "i": -1,
            "j": -1,
            "message": f"collision measured at step {int(k)} (γ = 1)",
            "source": "derived",
        }
        for k in steps[np.asarray(res.observations) > 0]
    ]
    hit = (np.argmax(b, axis=1) == true).astype(float)
    return Scene(
        "bars",
        _title(res),
        res.system,
        "localization",
        steps,
        values=b,
        fields={"marker": true[:, None].astype(float)},
        metrics={
            "belief at the true cell": _series(steps, b[np.arange(b.shape[0]), true]),
            "PMAP correct (eq. 6.9)": _series(steps, hit),
        },
        events=events,
    )


def _baseline(res) -> Scene:
    t = np.asarray(res.times, dtype=float)
    ft = np.asarray(res.frame_times, dtype=float)
    metrics = {k: _series(t, v) for k, v in res.series.items()}
    common = dict(metrics=metrics, events=_file_events(res))
    p = res.parameters
    if res.system == "track-guidance":
        m = int(p["cells"])
        h = np.stack(
            [np.bincount(b[b >= 0], minlength=m) / max(int((b >= 0).sum()), 1) for b in res.bins]
        )
        return Scene(
            "bars",
            _title(res),
            res.system,
            "baseline",
            ft,
            values=h,
            reference=np.asarray(res.arrays["pi"], dtype=float).tolist(),
            **common,
        )
    if res.system == "guidance":
        cols = int(p["cols"])
        bins = np.asarray(res.bins)
        n = bins.shape[1]
        # each agent drawn in its bin, at a fixed offset of its own (removed agents: NaN)
        off = np.random.default_rng(0).uniform(0.1, 0.9, size=(n, 2))
        x = np.stack([bins % cols + off[:, 0], bins // cols + off[:, 1]], axis=2).astype(float)
        x[bins < 0] = np.nan
        mask = np.asarray(res.arrays["keep_out"]).astype(bool).ravel()
        shapes = [
            {"type": "rect", "x": float(c % cols), "y": float(c // cols), "w": 1.0, "h": 1.0}
            for c in np.flatnonzero(mask)
        ]
        return Scene(
            "points", _title(res), res.system, "baseline", ft, positions=x, shapes=shapes, **common
        )
    if res.positions is None:
        return Scene(
            "points",
            _title(res),
            res.system,
            "baseline",
            np.zeros(0),
            missing=f"this {res.system} run kept no frames: its metrics are below",
            **common,
        )
    x = np.asarray(res.positions, dtype=float)
    fields = {}
    if res.velocities is not None:
        fields["speed"] = np.linalg.norm(res.velocities, axis=2)
        fields["heading"] = np.arctan2(res.velocities[..., 1], res.velocities[..., 0])
    elif res.heading is not None:
        fields["speed"] = np.full(x.shape[:2], float(p["speed"]))  # Vicsek: constant v
        fields["heading"] = np.asarray(res.heading, dtype=float)
    s = None
    if res.system == "flocking":
        s = float(p["d"]) * float(p["r_over_d"])
    return Scene(
        "points",
        _title(res),
        res.system,
        "baseline",
        ft,
        positions=x,
        fields=fields,
        s=s,
        strict=s is not None,  # Olfati-Saber's neighbours: ‖q_j − q_i‖ < r
        box=float(res.box),
        **common,
    )


def scene(res) -> Scene:
    """The viewer's scene of a recorded run.

    Parameters
    ----------
    res : RecordedRun
        Any run :func:`distswarm.load` opens.

    Returns
    -------
    Scene
        With ``missing`` set (and no frames) for a run that kept nothing to draw.

    Raises
    ------
    ParameterError
        If ``res`` is not a recorded run.
    """
    from ..records import RecordedRun

    if not isinstance(res, RecordedRun):
        raise ParameterError(f"not a recorded run: {type(res).__name__}")
    build = {
        "SimulationResult": _swarm,
        "LargeRunResult": _large,
        "UnicycleResult": _unicycles,
        "NavigationRun": _navigation,
        "LocalizationResult": _localization,
        "BaselineRun": _baseline,
    }.get(type(res).__name__)
    if build is None:
        raise ParameterError(f"no viewer for a run of kind {type(res).__name__}")
    return build(res)


def _asset(name: str) -> str:
    return resources.files("distswarm.viz").joinpath("static", name).read_text(encoding="utf-8")


def page_html(config: dict, *, embedded: dict | None = None) -> str:
    """The viewer page: its scripts and styles inline, so it loads nothing from a network.

    Parameters
    ----------
    config : dict
        ``window.DISTSWARM`` of the page: ``{"mode": "server", "files": [...]}`` or
        ``{"mode": "embedded"}``.
    embedded : dict, optional
        For an exported page: ``{"meta": ..., "frames": base64 str}``.

    Returns
    -------
    str
        The whole HTML document, ``<!doctype html>`` first: ``config`` (and an
        exported page's meta) as JSON safe inside its ``<script>`` elements, an
        exported page's frames as base64.
    """

    def js(s):  # our own scripts' text: nothing in it may close the element
        return s.replace("</", "<\\/")

    data = ""
    if embedded is not None:
        meta = json_for_script(embedded["meta"])
        data = (
            f'<script id="ds-meta" type="application/json">{meta}</script>\n'
            '<script id="ds-frames" type="application/octet-stream">'
            f"{embedded['frames']}</script>\n"
        )
    return (
        "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        f"<meta http-equiv='Content-Security-Policy' content=\"{CSP}\">"
        "<title>distswarm viewer</title>\n"
        f"<style>{_asset('uPlot.min.css')}</style>\n<style>{_asset('viewer.css')}</style>\n"
        "</head><body>\n"
        f"{data}"
        f"<script>window.DISTSWARM = {json_for_script(config)};</script>\n"
        f"<script>{js(_asset('uPlot.iife.min.js'))}</script>\n"
        f"<script>{js(_asset('viewer.js'))}</script>\n"
        "</body></html>\n"
    )


def export_page(res, path, *, max_bytes: int = 64 << 20) -> tuple[Path, int]:
    """Write one self-contained viewer page of a run: data embedded, works offline from a
    ``file://`` URL.

    A run whose frames exceed ``max_bytes`` (float32) is decimated evenly to fit (the
    first and last frame kept); the page's events and times refer to the kept frames.

    Parameters
    ----------
    res : RecordedRun
        Any run :func:`distswarm.load` opens.
    path : str or Path
        The page, ``.html``; written atomically.
    max_bytes : int, keyword-only
        The most bytes of frame data to embed (default 64 MiB), >= one frame.

    Returns
    -------
    (Path, int)
        The page and the number of frames it holds.

    Raises
    ------
    ParameterError
        For a suffix other than ``.html``, or ``max_bytes`` below one frame.
    """
    from .animate import frame_indices

    path = Path(path)
    if path.suffix.lower() not in (".html", ".htm"):
        raise ParameterError(f"the exported page must be .html, got {path.name!r}")
    sc = scene(res)
    per = 4 * sc.block
    if sc.frame_count and max_bytes < per:
        raise ParameterError(f"max_bytes must be at least one frame ({per} bytes), got {max_bytes}")
    keep = np.arange(0)
    if sc.frame_count:
        keep = frame_indices(sc.frame_count, max(1, max_bytes // per))
    frames = sc.frames(0, len(keep), keep) if len(keep) else b""
    meta = sc.meta(keep)
    meta["chunk"] = max(len(keep), 1)
    meta["decimated_from"] = sc.frame_count
    page = page_html(
        {"mode": "embedded"},
        embedded={"meta": meta, "frames": base64.b64encode(frames).decode("ascii")},
    )
    write_text(path, page)
    return path, len(keep)
