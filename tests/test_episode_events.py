"""Episodes and the event stream: determinism, round trips, E3 behaviour, no-sink cost."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

import alp3d_core.planning.mcts as mcts_module
from alp3d_core import AgentConfig, ListSink, MCTSConfig, event_from_dict, run_episode, stream_hash
from alp3d_core.events import (
    EVENT_TYPES,
    ActionChosen,
    AnchorUpdated,
    MemoryUpdated,
    NodeExpanded,
    StepEnded,
    positional_constructor,
)

FAST = AgentConfig(mcts=MCTSConfig(budget_sims=24))


@pytest.fixture(scope="module")
def recorded() -> tuple[ListSink, object]:
    sink = ListSink()
    result = run_episode(FAST, 0, 1, sinks=[sink])
    return sink, result


def test_same_config_and_seed_give_identical_streams(recorded: tuple[ListSink, object]) -> None:
    sink, _ = recorded
    again = ListSink()
    run_episode(FAST, 0, 1, sinks=[again])
    assert stream_hash(sink.events) == stream_hash(again.events)
    other = ListSink()
    run_episode(FAST, 1, 1, sinks=[other])
    assert stream_hash(other.events) != stream_hash(sink.events)


def test_events_round_trip_through_json(recorded: tuple[ListSink, object]) -> None:
    sink, _ = recorded
    rebuilt = [event_from_dict(json.loads(json.dumps(e.to_dict()))) for e in sink.events]
    assert [type(e) for e in rebuilt] == [type(e) for e in sink.events]
    assert stream_hash(rebuilt) == stream_hash(sink.events)
    kinds = {e.kind for e in sink.events}
    assert kinds >= set(EVENT_TYPES) - {"imagined_frame"}  # no pixels from the geometric oracle


def test_positional_constructors_build_the_same_frozen_events(
        recorded: tuple[ListSink, object]) -> None:
    sink, _ = recorded
    seen = set()
    for e in sink.events:
        if type(e) in seen:
            continue
        seen.add(type(e))
        values = [getattr(e, f.name) for f in dataclasses.fields(e)]  # type: ignore[arg-type]
        made = positional_constructor(type(e))(*values)
        assert type(made) is type(e) and made.to_dict() == e.to_dict()
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(made, dataclasses.fields(made)[0].name, 1)  # type: ignore[arg-type]
    assert len(seen) >= len(EVENT_TYPES) - 1
    memory = next(e for e in sink.events if isinstance(e, MemoryUpdated))
    fields = [getattr(memory, f.name) for f in dataclasses.fields(memory)][:-1]
    assert positional_constructor(MemoryUpdated)(*fields).lookup_missed is False  # the default
    with pytest.raises(TypeError):
        positional_constructor(MemoryUpdated)(*fields[:-1])  # a field missing


def test_bad_event_dict_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown event kind"):
        event_from_dict({"kind": "teleport"})
    with pytest.raises(ValueError, match="bad fields"):
        event_from_dict({"kind": "step_ended", "step": 1})


def test_stream_agrees_with_results(recorded: tuple[ListSink, object]) -> None:
    sink, result = recorded
    ends = sink.of(StepEnded)
    assert [e.success for e in ends] == [s.success for s in result.steps]  # type: ignore[attr-defined]
    anchors = sink.of(AnchorUpdated)
    assert len(anchors) == sum(s.actions for s in result.steps)  # type: ignore[attr-defined]
    assert len(sink.of(ActionChosen)) == len(anchors)
    assert all(e.rule == "max-q" and not e.zero[e.children.index(e.chosen)]
               for e in sink.of(ActionChosen) if e.chosen >= 0)
    assert len(sink.of(NodeExpanded)) > 0
    steps = [e for e in sink.of(MemoryUpdated) if e.entry == "step"]
    assert [e.sightings for e in steps] == [1, 2, 3, 4, 5]


def test_no_sink_builds_no_event(monkeypatch: pytest.MonkeyPatch) -> None:
    def boom(*args: object, **kwargs: object) -> None:
        raise AssertionError("an event was built with no sink attached")

    for name in ("_node_expanded", "_node_evaluated", "Backups", "NodeExpanded", "ActionChosen",
                 "PlanningStarted", "PlanningEnded", "RootAdvanced"):
        monkeypatch.setattr(mcts_module, name, boom)
    result = run_episode(FAST, 0, 2)
    assert len(result.steps) == 5


@pytest.mark.parametrize("variant", ["greedy", "3d-alp"])
def test_memory_steps_need_memory(variant: str) -> None:
    cfg = AgentConfig(variant=variant, mcts=MCTSConfig(budget_sims=24))
    mem = np.array([[s.success for s in run_episode(cfg, 0, e).steps[3:]] for e in range(3)])
    if variant == "greedy":
        assert mem.mean() <= 1 / 6  # it has no signal once A and B are occluded
    else:
        assert mem.mean() >= 5 / 6
