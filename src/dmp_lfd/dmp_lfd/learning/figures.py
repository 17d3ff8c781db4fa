"""The thesis's segmentation figures as PNG (matplotlib, Agg; no display, no pyplot state).

- ``<prefix>_gripper.png``: gripper-width velocity, smoothed, the noise band, the clusters and the
  grasp/release marks (thesis Figs. 3.4 and 4.4a).
- ``<prefix>_roll.png``: roll velocity, the band, rotation clusters and events, the manipulation
  intervals (Figs. 3.5, 4.4b, 4.7b).
- ``<prefix>_distance.png``: end-effector distance to each object with the accepted and rejected
  proximity candidates and the events found before (Figs. 3.7, 4.4c, 4.7c).
- ``<prefix>_trajectory.png``: the 3-D end-effector path coloured by segment with the events, their
  reference objects and gripper actions (Figs. 3.6, 3.8, 4.3a, 4.6a).
"""

from __future__ import annotations

import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from dmp_lfd.learning.segmentation import CandidateStatus, EventKind, GripperAction
from dmp_lfd.learning.task_learning import LearningResult

__all__ = ["render_segmentation_figures"]

_CANDIDATE_STYLE = {
    CandidateStatus.ACCEPTED: ("tab:green", "accepted"),
    CandidateStatus.TOO_CLOSE: ("tab:blue", "rejected: too close to an event"),
    CandidateStatus.MANIPULATED: ("tab:red", "rejected: object manipulated"),
}


def _save(fig: Figure, path: str) -> str:
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)
    return path


def _band_axes(ax, t, raw, smooth, threshold, unit, label):
    # The raw derivative of 1 kHz data is mostly noise: show its 10 ms means.
    block = max(1, int(round(0.01 / float(np.median(np.diff(t))))))
    m = (t.size // block) * block
    tb = t[:m].reshape(-1, block).mean(axis=1)
    rb = raw[:m].reshape(-1, block).mean(axis=1)
    ax.plot(
        tb,
        rb,
        color="tab:blue",
        lw=0.6,
        alpha=0.5,
        zorder=1,
        label=f"{label} ({block * 1000 * float(np.median(np.diff(t))):.0f} ms means)",
    )
    ax.plot(t, smooth, color="tab:green", lw=1.6, zorder=4, label=f"{label} smoothed")
    for y in (threshold, -threshold):
        ax.axhline(y, color="0.35", lw=0.9, ls="-")
    ax.axhspan(-threshold, threshold, color="0.8", alpha=0.5, lw=0, zorder=2, label="noise band")
    lim = max(3.0 * threshold, 1.15 * float(np.max(np.abs(smooth))) if smooth.size else 0.0)
    ax.set_ylim(-lim, lim)
    _time_axes(ax, t, unit)


def _time_axes(ax, t, ylabel: str) -> None:
    """Label a plot over the demonstration's time ``t`` [s] and fit its x range to it."""
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def _cluster_spans(ax, t, clusters, color: str, label: str) -> None:
    """Shade each cluster's time span; ``label`` names the first one in the legend."""
    for k, c in enumerate(clusters):
        ax.axvspan(
            t[c.first],
            t[c.last],
            color=color,
            alpha=0.3,
            lw=0,
            zorder=3,
            label=label if k == 0 else None,
        )


def _band_figure(seg, raw, smooth, threshold, unit, label, clusters, cluster_label):
    """A figure of one velocity: :func:`_band_axes` and its clusters; returns (fig, ax)."""
    fig = Figure(figsize=(10, 5.0))
    ax = fig.add_subplot()
    _band_axes(ax, seg.t, raw, smooth, threshold, unit, label)
    _cluster_spans(ax, seg.t, clusters, "tab:blue", cluster_label)
    return fig, ax


def _finish(fig: Figure, ax, title: str, legend_y: float = -0.16, ncol: int = 4) -> Figure:
    """Title, the legend centred below the axes, and a tight layout."""
    ax.set_title(title)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, legend_y), fontsize=8, ncol=ncol)
    fig.tight_layout()
    return fig


def _gripper_figure(result: LearningResult) -> Figure:
    seg = result.segmentation
    fig, ax = _band_figure(
        seg,
        seg.gripper_velocity,
        seg.gripper_velocity_smooth,
        seg.parameters.gripper_change_threshold,
        "gripper width velocity [m/s]",
        "dΓ/dt",
        seg.gripper_clusters,
        "gripper action (cluster)",
    )
    _cluster_spans(ax, seg.t, seg.gripper_clusters_rejected, "tab:orange", "too short (rejected)")
    shown = set()
    for ev in seg.events:
        if ev.kind != EventKind.GRIPPER:
            continue
        grasp = ev.gripper_action == GripperAction.GRASP
        style = dict(marker="s", color="c") if grasp else dict(marker="o", color="r")
        name = "grasp (close)" if grasp else "release (open)"
        ax.plot(
            ev.time,
            0.0,
            ls="none",
            ms=11,
            mfc="none",
            mew=2.4,
            zorder=5,
            label=None if name in shown else name,
            **style,
        )
        shown.add(name)
        ax.annotate(
            f"{ev.object or '-'}",
            (ev.time, 0.0),
            textcoords="offset points",
            xytext=(6, 10),
            fontsize=8,
        )
    return _finish(fig, ax, "Gripper events (thesis Fig. 3.4 / 4.4a)")


def _manipulation_lines(ax, seg, y, color="m", style="-"):
    for k, m in enumerate(seg.manipulations):
        ax.annotate(
            "",
            xy=(m.end_time, y),
            xytext=(m.start_time, y),
            arrowprops=dict(arrowstyle="<->", color=color, lw=1.8, ls=style),
        )
        ax.text(
            0.5 * (m.start_time + m.end_time),
            y,
            f"{m.object} held",
            color=color,
            ha="center",
            va="bottom",
            fontsize=8,
        )


def _roll_figure(result: LearningResult) -> Figure:
    seg = result.segmentation
    fig, ax = _band_figure(
        seg,
        seg.roll_velocity,
        seg.roll_velocity_smooth,
        seg.parameters.roll_angle_change_threshold,
        "roll velocity [rad/s]",
        "dΦ/dt",
        seg.rotation_clusters,
        "rotation (cluster)",
    )
    ylim = ax.get_ylim()
    _manipulation_lines(ax, seg, 0.8 * ylim[1])
    ax.plot([], [], color="m", lw=1.8, label="object manipulated")
    rot = [e for e in seg.events if e.kind == EventKind.ROTATION]
    if rot:
        ax.plot(
            [e.time for e in rot],
            [0.0] * len(rot),
            "D",
            color="r",
            ms=9,
            zorder=5,
            label="rotation event (start or end)",
        )
    else:
        ax.text(0.5, 0.08, "no rotation event", transform=ax.transAxes, ha="center", color="0.3")
    return _finish(
        fig, ax, "Rotation events while an object is held (thesis Fig. 3.5 / 4.4b / 4.7b)"
    )


def _distance_figure(result: LearningResult) -> Figure:
    seg = result.segmentation
    p = seg.parameters
    t = seg.t
    fig = Figure(figsize=(10, 5.6))
    ax = fig.add_subplot()
    colors = ["tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:gray"]
    for k, name in enumerate(seg.object_names):
        ax.plot(t, seg.distances[k], color=colors[k % len(colors)], lw=1.3, label=name)
    ax.axhline(
        p.object_distance_threshold,
        color="0.35",
        lw=0.9,
        ls="--",
        label=f"object_distance_threshold {p.object_distance_threshold:g} m",
    )
    for ev in seg.events:
        if ev.kind == EventKind.PROXIMITY:
            continue
        k = seg.object_names.index(ev.reference_object) if ev.reference_object else 0
        ax.plot(ev.time, seg.distances[k, ev.index], "x", color="k", ms=9, mew=2)
    ax.plot([], [], "x", color="k", ms=9, mew=2, label="event found before")
    top = float(np.max(seg.distances)) if seg.distances.size else 1.0
    ax.set_ylim(0.0, min(top * 1.05, max(0.5, 3.0 * p.object_distance_threshold)))
    _manipulation_lines(ax, seg, 0.93 * ax.get_ylim()[1], color="k", style="--")
    for status, (color, label) in _CANDIDATE_STYLE.items():
        cands = [c for c in seg.proximity_candidates if c.status == status]
        if cands:
            ax.plot(
                [c.time for c in cands],
                [c.distance for c in cands],
                "o",
                ms=11,
                mfc="none",
                mew=2.2,
                color=color,
                label=f"candidate {label}",
            )
    for c in seg.proximity_candidates:
        ax.axvspan(
            c.time - p.min_segment_duration,
            c.time + p.min_segment_duration,
            ymax=0.04,
            color=_CANDIDATE_STYLE[c.status][0],
            alpha=0.5,
            lw=0,
        )
    _time_axes(ax, t, "distance to end effector [m]")
    return _finish(
        fig,
        ax,
        "Proximity candidates (thesis Fig. 3.7 / 4.4c / 4.7c); "
        f"bars: ±min_segment_duration {p.min_segment_duration:g} s",
        legend_y=-0.14,
        ncol=3,
    )


def _plot_events(ax, seg, pos, numbers: dict) -> None:
    """Mark the events of ``seg`` on the 3-D axes, with labels and reference-object links."""
    groups: list[list] = []  # events at (nearly) the same place share one label
    for k, ev in enumerate(seg.events):
        p = pos[ev.index]
        ax.plot([p[0]], [p[1]], [p[2]], "D", color="r", ms=8)
        ref = f"({numbers[ev.reference_object]})" if ev.reference_object else "(-)"
        act = {GripperAction.GRASP: " [grasp]", GripperAction.RELEASE: " [release]"}.get(
            ev.gripper_action, ""
        )
        kind = {EventKind.ROTATION: " rotate", EventKind.PROXIMITY: " near"}.get(ev.kind, "")
        text = f"{k + 1}: {ref}{act}{kind}"
        for g in groups:
            if np.linalg.norm(g[0] - p) < 0.02:
                g[1].append(text)
                break
        else:
            groups.append((p, [text]))
        if ev.reference_object:
            o = seg.tracks[ev.reference_object].pose_at(ev.index)[0]
            ax.plot([p[0], o[0]], [p[1], o[1]], [p[2], o[2]], "--", color="r", lw=0.8)
    for p, texts in groups:
        ax.text(p[0], p[1] + 0.012, p[2] + 0.02, "\n".join(texts), fontsize=9, color="darkred")


def _trajectory_figure(result: LearningResult) -> Figure:
    seg = result.segmentation
    task = result.task
    pos = result.positions
    t = seg.t
    fig = Figure(figsize=(9, 7.5))
    ax = fig.add_subplot(projection="3d")
    cmap = [
        "tab:blue",
        "tab:orange",
        "tab:green",
        "tab:red",
        "tab:purple",
        "tab:brown",
        "tab:pink",
        "tab:olive",
        "tab:cyan",
    ]
    step = max(1, pos.shape[0] // 5000)
    reasons = {round(ev.time, 6): ev.reference_reason for ev in seg.events}
    for k, s in enumerate(task.segments):
        sel = (t >= s.start_time) & (t <= s.end_time)
        idx = np.flatnonzero(sel)[::step]
        end = {GripperAction.GRASP: "grasp", GripperAction.RELEASE: "release"}.get(
            s.gripper_action,
            {
                EventKind.ROTATION: "rotation",
                EventKind.PROXIMITY: "proximity",
                EventKind.END: "end",
            }.get(s.event_kind, ""),
        )
        ref = f", goal relative to {s.reference_object}" if s.reference_object else ""
        reason = reasons.get(round(s.end_time, 6), "") if s.reference_object else ""
        ax.plot(
            pos[idx, 0],
            pos[idx, 1],
            pos[idx, 2],
            color=cmap[k % len(cmap)],
            lw=2,
            label=f"segment {k + 1}: to {end}{ref}" + (f"\n    ({reason})" if reason else ""),
        )
    numbers = {name: i + 1 for i, name in enumerate(seg.object_names)}
    for name in seg.object_names:
        track = seg.tracks[name]
        ps = np.asarray(track.positions)
        ax.plot(ps[:, 0], ps[:, 1], ps[:, 2], "s", color="k", ms=8, mfc="0.8")
        if len(ps) > 1:
            ax.plot(ps[:, 0], ps[:, 1], ps[:, 2], ":", color="0.4", lw=1)
        ax.text(ps[0, 0], ps[0, 1], ps[0, 2] - 0.03, f"({numbers[name]}) {name}", fontsize=9)
    _plot_events(ax, seg, pos, numbers)
    ax.plot([pos[0, 0]], [pos[0, 1]], [pos[0, 2]], "o", color="k", ms=6)
    ax.text(pos[0, 0], pos[0, 1], pos[0, 2] + 0.02, "start", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    span = np.ptp(pos, axis=0).max() / 2 + 0.05
    center = 0.5 * (pos.min(axis=0) + pos.max(axis=0))
    ax.set_xlim(center[0] - span, center[0] + span)
    ax.set_ylim(center[1] - span, center[1] + span)
    ax.set_zlim(center[2] - span, center[2] + span)
    ax.set_title(
        "Segmented demonstration: red diamonds are task-critical events labelled\n"
        "with the reference object and gripper action (thesis Figs. 3.8 / 4.3a / 4.6a)",
        fontsize=10,
    )
    ax.legend(loc="upper left", fontsize=7)
    ax.view_init(elev=22, azim=-60)
    fig.tight_layout()
    return fig


def render_segmentation_figures(result: LearningResult, directory: str, prefix: str = "") -> list:
    """Write the four segmentation figures of ``result`` as PNG files into ``directory``.

    Returns
    -------
    list of str
        The paths written, in the order gripper, roll, distance, trajectory.
    """
    os.makedirs(directory, exist_ok=True)
    prefix = prefix or result.task.name
    paths = []
    for suffix, make in (
        ("gripper", _gripper_figure),
        ("roll", _roll_figure),
        ("distance", _distance_figure),
        ("trajectory", _trajectory_figure),
    ):
        paths.append(_save(make(result), os.path.join(directory, f"{prefix}_{suffix}.png")))
    return paths
