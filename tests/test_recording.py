"""Recordings: a fresh .rrd read back matches the events that made it; bad files are refused in
one line; inspect shows the same tree statistics as the live run."""

from __future__ import annotations

import dataclasses
import io
import json
import os
import subprocess
import sys
import time
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rerun as rr
from PIL import Image
from rerun.chunk import RrdReader

from alp3d_cli.main import main
from alp3d_core import (
    STEPS,
    AgentConfig,
    KinematicBridge,
    MCTSConfig,
    build_scene,
    run_episode,
    stream_hash,
)
from alp3d_core.e3.episode import EpisodeRunner
from alp3d_core.events import (
    ActionChosen,
    AnchorUpdated,
    Backups,
    BaseSink,
    ListSink,
    NodeExpanded,
    PlanningEnded,
    RealFrame,
    StepEnded,
)
from alp3d_core.events.codec import event_to_dict
from alp3d_viz.live.app import LiveApp
from alp3d_viz.live.panels import RunTab
from alp3d_viz.live.tables import status_text
from alp3d_viz.live.view_state import ViewState
from alp3d_viz.record.codec import decode_event, encode_event
from alp3d_viz.record.recorder import record_episodes
from alp3d_viz.record.rerun_sink import EVENTS_ENTITY, RerunSink
from alp3d_viz.record.rrd_io import RecordingError, read_events, read_recording
from alp3d_viz.session import RecordedSession
from tests.browser import free_port, wait_until

CFG = AgentConfig(mcts=MCTSConfig(budget_sims=24))


class _Probe(BaseSink):
    """Keeps the live planner's snapshot at every planning cycle (the ground truth)."""

    wants_frames = False

    def __init__(self) -> None:
        self.runner: EpisodeRunner | None = None
        self.snaps: list[object] = []

    def handle(self, event: object) -> None:
        if isinstance(event, PlanningEnded) and self.runner is not None:
            self.snaps.append(self.runner.tree_snapshot())


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[object], list]:
    out = tmp_path_factory.mktemp("rec") / "episode.rrd"
    results = record_episodes(CFG, seed=0, episodes=[1], out=out, progress=False)
    return out, results, read_events(out)


def _scalars(path: Path, entity: str) -> list[float]:

    rows: list[tuple[int, float]] = []  # chunks need not come in time order
    for chunk in RrdReader(path).stream().filter(content=entity).to_chunks():
        rb = chunk.to_record_batch()
        col = [n for n in rb.schema.names if n.endswith("scalars") or "Scalars" in n]
        for i, v in zip(rb.column("event").to_pylist(), rb.column(col[0]).to_pylist()):
            rows.append((i, float(v[0])))
    return [v for _, v in sorted(rows)]


def test_events_rebuilt_from_file_equal_the_originals(recording, tmp_path: Path) -> None:
    _, _, events = recording
    sink = ListSink()  # a fresh run of the same config and seed: the same stream
    run_episode(CFG, 0, 1, sinks=[sink])
    assert sum(isinstance(e, NodeExpanded) for e in events) > 0
    # By default frames are stored as JPEG RGB and depth in 1 mm steps: everything else is
    # exact, and the pixels are within what those encodings promise.
    assert len(events) == len(sink.events)
    frames = 0
    for got, want in zip(events, sink.events):
        if not isinstance(want, RealFrame):
            assert stream_hash([got]) == stream_hash([want])
            continue
        frames += 1
        assert isinstance(got, RealFrame) and got.camera == want.camera
        np.testing.assert_array_equal(got.c2w, want.c2w)
        assert want.rgb is not None and got.rgb is not None and got.rgb.shape == want.rgb.shape
        assert np.abs(got.rgb.astype(int) - want.rgb).mean() < 3.0
        assert want.depth is not None and got.depth is not None
        assert np.abs(got.depth - want.depth).max() <= 0.5e-3 + 1e-6
        np.testing.assert_array_equal(got.segmentation, want.segmentation)
    assert frames > 0
    # With --lossless-frames the stream is the same, bit for bit.
    exact = tmp_path / "exact.rrd"
    record_episodes(CFG, seed=0, episodes=[1], out=exact, lossless=True, progress=False)
    assert stream_hash(read_events(exact)) == stream_hash(sink.events)


def test_tree_success_and_robot_pose_in_file(recording) -> None:
    path, results, events = recording

    n_expanded = sum(isinstance(e, NodeExpanded) for e in events)
    labels = set()
    for chunk in RrdReader(path).stream().filter(content="/world/tree/nodes").to_chunks():
        rb = chunk.to_record_batch()
        col = [n for n in rb.schema.names if "text" in n.lower() or "label" in n.lower()]
        for row in rb.column(col[0]).to_pylist():
            labels.update(row or [])
    assert len(labels) == n_expanded  # every expanded node is drawn at some point
    success = _scalars(path, "/metrics/task/step_success")
    assert success == [1.0 if s.success else 0.0 for s in results[0].steps]
    # The logged hand pose after each action equals FK of the executed (measured) q.
    scene = build_scene()
    bridge = KinematicBridge(scene)
    rows = []  # (event index, translation): chunks need not come in time order
    for chunk in RrdReader(path).stream().filter(content="/world/robot/hand").to_chunks():
        rb = chunk.to_record_batch()
        tcol = [n for n in rb.schema.names if n.endswith("translation")]
        if tcol:
            index = rb.column("event").to_pylist()
            rows += [(i, np.array(v[0])) for i, v in zip(index, rb.column(tcol[0]).to_pylist())]
    poses = [p for _, p in sorted(rows, key=lambda r: r[0])]
    executed = [e.q_measured for e in events if isinstance(e, AnchorUpdated)]
    assert len(poses) == len(executed) + 1  # plus the home pose at the start
    T_hand = np.linalg.inv(scene.T_hand_cam)
    for pose, q in zip(poses[1:], executed):
        np.testing.assert_allclose(pose, (bridge.c2w(q) @ T_hand)[:3, 3], atol=1e-5)
    assert sum(isinstance(e, StepEnded) for e in events) == 5


def test_inspect_shows_the_live_tree_statistics(tmp_path: Path) -> None:
    probe = _Probe()


    out = tmp_path / "probe.rrd"
    rec = rr.RecordingStream("alp3d", recording_id="probe")
    rec.save(str(out))
    sink = RerunSink(rec, frames=False, imagined_every=0)
    runner = EpisodeRunner(CFG, 0, 2, sinks=[sink, probe])
    probe.runner = runner
    for step in STEPS:
        runner.run_step(*step)
    runner.finish()
    sink.close()
    session = RecordedSession(read_events(out))
    try:
        for live in probe.snaps:
            session.step("cycle")
            _, snap = session.snapshot()
            assert snap is not None
            assert snap.root == live.root  # type: ignore[attr-defined]
            np.testing.assert_array_equal(snap.visits, live.visits)  # type: ignore[attr-defined]
            np.testing.assert_allclose(np.nan_to_num(snap.q_value),
                                       np.nan_to_num(live.q_value))  # type: ignore[attr-defined]
        # Scrubbing backwards gives the earlier tree again.
        session.step_back("cycle")
        _, back = session.snapshot()
        assert back is not None
        np.testing.assert_array_equal(back.visits, probe.snaps[-2].visits)  # type: ignore[attr-defined]
    finally:
        session.close()


@pytest.mark.parametrize("kind", ["truncated", "random"])
@pytest.mark.parametrize("command", ["replay", "inspect"])
def test_bad_files_give_one_line_errors(recording, tmp_path: Path, kind: str, command: str,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    path, _, _ = recording
    bad = tmp_path / f"{kind}.rrd"
    data = path.read_bytes()
    # Cut before its first step was complete (a cut later keeps the complete steps: below).
    bad.write_bytes(data[:3000] if kind == "truncated" else np.random.default_rng(0).bytes(4096))
    rc = main([command, str(bad)])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1 and "Traceback" not in err and str(bad) in err
    assert ("before its first E3 step was complete" if kind == "truncated"
            else "not a readable rerun recording") in err


def test_interrupted_recording_keeps_complete_steps(tmp_path: Path) -> None:


    out = tmp_path / "crash.rrd"
    rec = rr.RecordingStream("alp3d", recording_id="crash")
    rec.save(str(out))
    runner = EpisodeRunner(CFG, 0, 4, sinks=[RerunSink(rec, frames=False)])
    runner.run_step(*STEPS[0])
    runner.run_step(*STEPS[1])
    gen = runner.iter_step(*STEPS[2])
    next(gen)  # mid-step 3, the process "dies": no close, no footer
    events = read_events(out)
    assert [e.step for e in events if isinstance(e, StepEnded)] == [1, 2]
    # rerun itself reads the footer-less file (its viewer opens such files the same way).
    opened = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "print",
                             str(out)], capture_output=True, text=True, timeout=120,
                            check=False)
    assert opened.returncode == 0, opened.stderr[-500:]


def test_a_failure_on_the_recorders_thread_reaches_the_episode(tmp_path: Path) -> None:
    rec = rr.RecordingStream("alp3d", recording_id="fails")
    rec.save(str(tmp_path / "fails.rrd"))
    sink = RerunSink(rec, frames=False, imagined_every=0)

    def full_disk(event: object) -> None:
        raise OSError("No space left on device")

    sink._handlers[AnchorUpdated] = full_disk  # the recorder's thread fails at the first action
    runner = EpisodeRunner(CFG, 0, 0, sinks=[sink])
    with pytest.raises(OSError, match="No space left"):  # at the step's end, not later
        runner.run_step(*STEPS[0])
    with pytest.raises(OSError, match="No space left"):
        sink.close()
    sink.close()  # closing again does nothing


def test_a_recorder_left_open_mid_search_does_not_hold_the_exit(tmp_path: Path) -> None:
    # The recorder's thread waits while the planner searches; a process that never ends the
    # search (nor closes the sink) must still exit.
    script = f"""
import numpy as np, rerun as rr
from alp3d_core.events import StepStarted
from alp3d_viz.record.rerun_sink import RerunSink
rec = rr.RecordingStream("alp3d", recording_id="open")
rec.save({str(tmp_path / "open.rrd")!r})
sink = RerunSink(rec, frames=False, imagined_every=0)
sink._loud.clear()  # inside a search that never ends
for step in (1, 2):
    sink.handle(StepStarted(step=step, goal_label="A", memory_required=False,
                            goal_true=np.zeros(3)))
"""
    done = subprocess.run([sys.executable, "-c", script], check=False, timeout=120,
                          capture_output=True,
                          env={**os.environ, "MUJOCO_GL": "egl"})
    assert done.returncode == 0, done.stderr.decode()[-2000:]


def test_events_of_another_alp3d_version_are_refused_by_name(tmp_path: Path) -> None:


    out = tmp_path / "old.rrd"
    rec = rr.RecordingStream("alp3d", recording_id="old")
    rec.save(str(out))
    old = 'j:{"kind":"backup","cycle":1,"simulation":1,"path":[0],"value":0.5,"visits":[1]}'
    rec.send_columns(EVENTS_ENTITY, indexes=[rr.TimeColumn("event", sequence=[0])],
                     columns=rr.AnyValues.columns(json=[old]))
    rec.flush()
    rec.disconnect()
    with pytest.raises(RecordingError, match=r"'backup'.*another alp3d version"):
        read_events(out)


def test_missing_file_is_reported() -> None:
    with pytest.raises(RecordingError, match="no such file"):
        read_events("/nonexistent/x.rrd")


SAMPLE = Path(__file__).resolve().parent.parent / "recordings" / "sample_e3.rrd"


def test_inspect_on_the_sample_matches_a_live_run_of_it() -> None:
    events = read_events(SAMPLE)
    session = RecordedSession(events)
    probe = _Probe()
    start = events[0]
    runner = EpisodeRunner(session.config, start.seed, start.episode, sinks=[probe])  # type: ignore[attr-defined]
    probe.runner = runner
    for step in STEPS:
        runner.run_step(*step)
    runner.finish()
    try:
        assert len(probe.snaps) > 5
        for live in probe.snaps:
            session.step("cycle")
            _, snap = session.snapshot()
            assert snap is not None and snap.root == live.root  # type: ignore[attr-defined]
            np.testing.assert_array_equal(snap.visits, live.visits)  # type: ignore[attr-defined]
            np.testing.assert_allclose(np.nan_to_num(snap.q_value),
                                       np.nan_to_num(live.q_value))  # type: ignore[attr-defined]
    finally:
        session.close()


def test_sample_recording_is_verified_by_rerun() -> None:
    assert SAMPLE.stat().st_size <= 10 * 2**20
    out = subprocess.run([str(Path(sys.executable).parent / "rerun"), "rrd", "verify",
                          str(SAMPLE)], capture_output=True, text=True, timeout=120,
                            check=False)
    assert out.returncode == 0, out.stderr[-500:]


def _view_state_summary(v: ViewState) -> tuple[object, ...]:
    ep = v.ep
    return (ep.step, ep.goal_label, len(ep.trajectory), tuple(s.step for s in ep.steps),
            ep.last_choice, ep.actions, sorted(ep.remembered), sorted(v.frames),
            {k: list(h) for k, h in v.history.items()})


def test_a_jump_rebuilds_what_stepping_there_builds(recording) -> None:
    _, _, events = recording
    jumper = RecordedSession(events, keyframe_every=100)
    view = ViewState()
    jumper.attach(view, reset=view.reset)
    try:
        jumper.seek(jumper.length)  # the first way forward leaves keyframes behind
        assert len(jumper.keyframes) >= 2, jumper.keyframes
        targets = np.random.default_rng(5).integers(0, jumper.length + 1, 12).tolist()
        for pos in [*targets, 0, jumper.length, jumper.keyframes[0]]:
            jumper.seek(pos)
            stepper = RecordedSession(events)  # from the start, event by event
            other = ViewState()
            stepper.attach(other, reset=other.reset)
            stepper.seek(pos)
            a, b = jumper.snapshot()[1], stepper.snapshot()[1]
            assert (a is None) == (b is None), pos
            if a is not None and b is not None:
                assert (a.root, a.size, a.cycle) == (b.root, b.size, b.cycle), pos
                for name in ("visits", "parent", "depth", "alive", "tcp"):
                    np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
                np.testing.assert_array_equal(np.nan_to_num(a.q_value), np.nan_to_num(b.q_value))
            assert _view_state_summary(view) == _view_state_summary(other), pos
            assert jumper.status() == stepper.status(), pos
            stepper.close()
        with pytest.raises(ValueError, match="outside the recording"):
            jumper.seek(jumper.length + 1)
    finally:
        jumper.close()


class _SizeAtStepEnds(BaseSink):
    """After the recorder (earlier in the sink list) flushed a step, the file's size then."""

    wants_frames = False

    def __init__(self, path: Path) -> None:
        self.path, self.sizes = path, []

    def handle(self, event: object) -> None:
        if isinstance(event, StepEnded):
            self.sizes.append(self.path.stat().st_size)


def test_a_cut_recording_keeps_every_step_completed_before_the_cut(tmp_path: Path) -> None:
    out = tmp_path / "whole.rrd"
    rec = rr.RecordingStream("alp3d", recording_id="cut")
    rec.save(str(out))
    sink = RerunSink(rec)
    probe = _SizeAtStepEnds(out)
    run_episode(CFG, 0, 2, sinks=[sink, probe])
    sink.close()
    rec.disconnect()
    sizes = probe.sizes
    data = out.read_bytes()
    full = [encode_event(e) for e in read_events(out)]
    ends = [i for i, e in enumerate(read_events(out)) if isinstance(e, StepEnded)]
    rng = np.random.default_rng(11)
    for offset in sorted({*rng.integers(sizes[0], len(data), 8).tolist(), sizes[1],
                          len(data) - 100}):
        cut = tmp_path / f"cut{offset}.rrd"
        cut.write_bytes(data[:offset])
        got = read_recording(cut)
        done = sum(s <= offset for s in sizes)  # steps flushed whole before the cut
        steps = sum(isinstance(e, StepEnded) for e in got.events)
        assert done <= steps <= min(done + 1, len(sizes)), (offset, done, steps)
        assert [encode_event(e) for e in got.events] == full[:len(got.events)], offset
        assert len(got.events) in (ends[steps - 1] + 1, ends[steps - 1] + 2)  # at a step end
        assert got.note is not None and f"recovered {steps} complete E3 step" in got.note
        assert f"of {offset:,}" in got.note
    early = tmp_path / "early.rrd"
    early.write_bytes(data[:sizes[0] // 3])
    with pytest.raises(RecordingError, match="before its first E3 step was complete"):
        read_recording(early)


def test_kill_9_during_step_3_keeps_steps_1_and_2(tmp_path: Path) -> None:
    out = tmp_path / "run.rrd"
    proc = subprocess.Popen([sys.executable, "-m", "alp3d_cli", "record", "--out", str(out),
                             "--quiet"], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, env={**os.environ, "MUJOCO_GL": "egl"})

    def steps_on_disk() -> int:
        try:
            return sum(isinstance(e, StepEnded) for e in read_events(out))
        except RecordingError:
            return 0

    try:
        assert wait_until(lambda: steps_on_disk() >= 2, timeout=300, every=0.05)
        proc.kill()  # SIGKILL, inside step 3
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    got = read_recording(out)
    steps = [e.step for e in got.events if isinstance(e, StepEnded)]
    assert steps[:2] == [1, 2] and steps == list(range(1, len(steps) + 1)), steps
    assert got.note is not None and "cut short" in got.note
    assert len(steps) < len(STEPS)


def _write_rows(path: Path, texts: list[str], fmt: int | None,
                blobs: list[bytes] | None = None) -> None:
    rec = rr.RecordingStream("alp3d", recording_id=path.stem)
    rec.save(str(path))
    if fmt is not None:
        rec.log(EVENTS_ENTITY, rr.AnyValues(format=fmt), static=True)
    columns = (rr.AnyValues.columns(json=texts) if blobs is None else rr.AnyValues.columns(
        json=texts, blob=[np.frombuffer(b, np.uint8) for b in blobs]))
    rec.send_columns(EVENTS_ENTITY, indexes=[rr.TimeColumn("event", sequence=range(len(texts)))],
                     columns=columns)
    rec.flush()
    rec.disconnect()


def test_format_1_files_are_read_and_newer_formats_refused_by_name(recording,
                                                                   tmp_path: Path) -> None:
    _, _, events = recording
    some = [e for e in events if not isinstance(e, RealFrame)][:30]
    old = tmp_path / "format1.rrd"  # how the first recordings stored events
    _write_rows(old, ["j:" + json.dumps(event_to_dict(e)) for e in some], None)
    assert stream_hash(read_events(old)) == stream_hash(some)
    newer = tmp_path / "format9.rrd"
    _write_rows(newer, [encode_event(e)[0] for e in some], 9)
    with pytest.raises(RecordingError, match=r"format 9; this alp3d reads formats 1 to 4"):
        read_events(newer)


def _format2_row(event: RealFrame) -> tuple[str, bytes]:
    """A real frame as format 2 stored it: depth and segmentation as 16-bit PNGs."""
    def png(a: np.ndarray) -> bytes:
        buf = io.BytesIO()
        Image.fromarray(a).save(buf, format="PNG")
        return buf.getvalue()

    assert event.depth is not None and event.segmentation is not None
    depth = png(np.clip(np.rint(event.depth / 1e-3), 0, 65535).astype(np.uint16))
    seg = png((event.segmentation.astype(np.int32) + 32768).astype(np.uint16))
    d = event_to_dict(dataclasses.replace(event, rgb=None, depth=None, segmentation=None))
    d["depth"] = {"__img__": ["png-depth", "<f4", list(event.depth.shape), 0, len(depth)]}
    d["segmentation"] = {"__img__": ["png-seg", "<i2", list(event.segmentation.shape),
                                     len(depth), len(depth) + len(seg)]}
    return json.dumps(d), depth + seg


def test_format_2_frames_read_as_they_were_stored(recording, tmp_path: Path) -> None:
    _, _, events = recording
    frames = [e for e in events if isinstance(e, RealFrame)][:4]
    assert frames
    old = tmp_path / "format2.rrd"
    rows = [_format2_row(e) for e in frames]
    _write_rows(old, [t for t, _ in rows], 2, [b for _, b in rows])
    back = read_events(old)
    for got, want in zip(back, frames, strict=True):  # the 1 mm steps read back alike
        assert got.rgb is None
        np.testing.assert_array_equal(got.depth, want.depth)
        np.testing.assert_array_equal(got.segmentation, want.segmentation)


def test_format_3_rows_with_base64_arrays_are_still_read(recording, tmp_path: Path) -> None:
    _, _, events = recording
    some = [e for e in events if not isinstance(e, RealFrame)][:40]
    frame = next(e for e in events if isinstance(e, RealFrame) and e.depth is not None)
    assert frame.depth is not None and frame.segmentation is not None
    # Format 3 kept every array but the pixels as base64 inside the text.
    texts, blobs = [json.dumps(event_to_dict(e)) for e in some], [b""] * len(some)
    d = event_to_dict(dataclasses.replace(frame, rgb=None, depth=None, segmentation=None))
    depth, seg = zlib.compress(frame.depth.tobytes()), zlib.compress(frame.segmentation.tobytes())
    d["depth"] = {"__img__": ["zlib", "<f4", list(frame.depth.shape), 0, len(depth)]}
    d["segmentation"] = {"__img__": ["zlib", "<i2", list(frame.segmentation.shape), len(depth),
                                     len(depth) + len(seg)]}
    old = tmp_path / "format3.rrd"
    _write_rows(old, [*texts, json.dumps(d)], 3, [*blobs, depth + seg])
    back = read_events(old)
    assert stream_hash(back[:-1]) == stream_hash(some)
    np.testing.assert_array_equal(back[-1].depth, frame.depth)  # type: ignore[attr-defined]
    assert stream_hash([dataclasses.replace(back[-1], rgb=None)]) == stream_hash(
        [dataclasses.replace(frame, rgb=None)])


def _arrays(value: object) -> list[np.ndarray]:
    if isinstance(value, np.ndarray):
        return [value]
    return [a for v in value for a in _arrays(v)] if isinstance(value, tuple) else []


def _stored(value: object) -> list[list[object]]:
    if isinstance(value, dict):
        return [value["__nd__"]] if "__nd__" in value else []
    return [s for v in value for s in _stored(v)] if isinstance(value, list) else []


def test_event_arrays_are_stored_as_raw_bytes_in_the_blob(recording) -> None:
    _, _, events = recording
    kinds = set()
    for e in events:
        if isinstance(e, RealFrame):
            continue
        text, blob = encode_event(e)
        fields = json.loads(text)
        stored = [s for v in fields.values() for s in _stored(v)]
        arrays = [a for f in dataclasses.fields(e) for a in _arrays(getattr(e, f.name))]
        assert len(stored) == len(arrays)
        assert all(len(s) == 4 for s in stored)  # dtype, shape, start, end: no text copy
        assert len(blob) == sum(a.nbytes for a in arrays)
        if arrays:
            kinds.add(e.kind)
        assert stream_hash([decode_event(text, blob)]) == stream_hash([e])
    assert len(kinds) >= 5


def test_each_command_on_a_recording_calls_on_point_once_its_state_is_in_place(
        recording) -> None:
    _, _, events = recording
    session = RecordedSession(events)
    seen: list[tuple[int, str]] = []
    session.on_point = lambda: seen.append((session.position, session.status().paused_reason))
    try:
        session.step("cycle")
        after_cycle = session.position
        session.step("action")
        session.step_back("cycle")
        session.seek(5)
        session.restart()
        assert seen == [(after_cycle, "stepped one cycle"),
                        (seen[1][0], "stepped one action"),
                        (seen[2][0], "back one cycle"), (5, ""), (0, "restarted")]
        assert 0 < after_cycle < seen[1][0] and seen[2][0] < seen[1][0]
        with pytest.raises(ValueError, match="outside the recording"):
            session.seek(session.length + 1)
        assert len(seen) == 5  # a refused jump moved nothing
    finally:
        session.close()


def test_a_step_on_a_recording_is_drawn_at_once_not_at_the_next_tick(recording) -> None:
    # The draw loop polls rarely here; only the session's on_point can bring the redraw.
    _, _, events = recording
    session = RecordedSession(events)
    app = LiveApp(session.config, port=free_port(), session=session, start_playing=False)
    try:
        app.paused_tick_s = 120.0
        time.sleep(0.5)  # the loop's current short wait ends; the next one is long
        session.step("cycle")
        shown = f"event {session.position} of {session.length}"
        assert wait_until(lambda: shown in app.readouts.status_md.content, timeout=20), \
            app.readouts.status_md.content
    finally:
        app.close()


def test_a_slow_recorder_writes_the_same_chunks(tmp_path: Path,
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    # How rerun cuts a recording into chunks must not depend on the machine's speed: a
    # recorder that stalls mid-step (past rerun's default 200 ms tick) writes the same chunks.
    def chunks(path: Path) -> list[tuple[str, int]]:
        return sorted((str(c.entity_path), c.num_rows)
                      for c in RrdReader(path).stream().to_chunks())

    fast, slow = tmp_path / "fast.rrd", tmp_path / "slow.rrd"
    record_episodes(CFG, seed=0, episodes=[3], out=fast, frames=False, imagined_every=0,
                    progress=False)
    step_started = RerunSink._step_started

    def stalled(self: RerunSink, event: object) -> None:
        step_started(self, event)  # type: ignore[arg-type]
        time.sleep(0.3)

    monkeypatch.setattr(RerunSink, "_step_started", stalled)
    record_episodes(CFG, seed=0, episodes=[3], out=slow, frames=False, imagined_every=0,
                    progress=False)
    assert chunks(slow) == chunks(fast)


def test_the_status_counts_a_recordings_cycles_as_a_live_run_does(tmp_path: Path) -> None:
    """Per episode, the cycles done and the simulations of the cycle just done or under way
    (a recording used to show 0 simulations for every cycle, and counted cycles on into the
    next episode)."""
    out = tmp_path / "two.rrd"
    record_episodes(CFG, seed=0, episodes=[1, 2], out=out, frames=False, progress=False)
    events = read_events(out)
    per_cycle, sims = [], 0  # from the stream: a cycle's backups, one path per simulation
    for e in events:
        if isinstance(e, Backups):
            sims += len(e.paths)
        elif isinstance(e, ActionChosen):
            per_cycle.append(sims)
            sims = 0
    session = RecordedSession(events)
    try:
        shown: list[int] = []
        cycles: list[tuple[int, int]] = []
        while True:
            session.step("cycle")
            st = session.status()
            if st.finished:
                break
            assert not st.planning
            shown.append(st.cycle_simulations)
            cycles.append((session.episode, st.cycles))
        assert shown == per_cycle and max(shown) == CFG.mcts.budget_sims
        second = [c for ep, c in cycles if ep == 2]
        assert second and second[0] == 1 and second == list(range(1, len(second) + 1))
        # Paused inside a cycle: the cycle under way and how far it has gone.
        session.seek(0)
        session.step("cycle")
        session.step("simulation")
        st = session.status()
        assert st.planning and st.cycles == 1 and st.cycle_simulations == 1
        assert "in cycle 2, 1 simulation of 24 so far" in status_text(st, session.snapshot()[1])
    finally:
        session.close()


@pytest.fixture()
def scrubbing(recording) -> Iterator[tuple[RecordedSession, RunTab]]:
    """A recording in the debugger, and its Run tab with the scrub bar."""
    _, _, events = recording
    session = RecordedSession(events)
    app = LiveApp(session.config, port=free_port(), session=session, start_playing=False)
    try:
        assert app.run_tab.scrub is not None
        yield session, app.run_tab
    finally:
        app.close()


def _from_the_page(scrub: Any, value: int) -> None:
    """As viser takes the page's message, first part: the value is set (callbacks next)."""
    scrub._impl.value = value


def _callbacks(scrub: Any) -> None:
    """The second part: the update callbacks run."""
    for callback in scrub._impl.update_cb:
        callback(None)


def test_a_position_entered_on_the_scrub_bar_survives_a_redraw_before_its_seek(
        scrubbing) -> None:
    """The draw loop moves the scrub bar to the session's position. It must not write that
    over a position the user has just entered whose seek has not run yet: the entry was
    lost (about one move in twenty in the bench had to be sent again)."""
    session, tab = scrubbing
    tab.follow(session)
    target = session.length // 2
    _from_the_page(tab.scrub, target)
    tab.follow(session)  # a redraw in between
    assert tab.scrub.value == target
    _callbacks(tab.scrub)
    assert session.position == target
    tab.follow(session)
    assert tab.scrub.value == target
    session.step("cycle")  # the session moves: the bar follows
    tab.follow(session)
    assert tab.scrub.value == session.position != target


def test_a_refused_scrub_value_puts_the_bar_back_where_the_session_is(scrubbing) -> None:
    """A raw message may set the bar past the recording's end: no seek, and the bar shows the
    session's position again at once (the draw loop only follows the session's moves)."""
    session, tab = scrubbing
    before = session.position
    _from_the_page(tab.scrub, session.length + 10**6)
    _callbacks(tab.scrub)
    assert session.position == before and tab.scrub.value == before
