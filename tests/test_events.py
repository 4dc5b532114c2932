"""events.py: typed events carry the payload keys the log and report always had, and never share arrays."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from xjac.events import (
    AT_TIME,
    Collision,
    JointLimit,
    Lost,
    Passage,
    Switch,
    Violation,
    ViolationFound,
    When,
    said,
    singularity_hit,
    vector,
)


def test_a_hit_payload_has_the_logged_keys_and_its_kind() -> None:
    joints = np.array([0.1, 0.2, 0.3])
    hit = singularity_hit(1.5, "algorithmic", "crossing", joints, np.array([1.0, 2.0]), 0.5, 1e-9, "manip", True)
    assert hit.kind == "singularity"
    assert list(hit.data) == ["kind", "shape", "joints", "tip", "sigma_min_J", "sigma_min_Je", "constraint", "passed"]
    assert hit.data["kind"] == "algorithmic" and hit.data["joints"] == [0.1, 0.2, 0.3]
    joints[0] = 99.0  # the caller's array is not shared
    assert hit.joints[0] == 0.1
    assert "algorithmic singularity (crossing)" in hit.message and hit.message.endswith("; passed")
    with pytest.raises(dataclasses.FrozenInstanceError):
        hit.time = 2.0  # type: ignore[misc]


def test_switch_payload_spells_from_and_to_and_refusals_have_their_own_kind() -> None:
    taken = Switch(1.0, "m", "a", "b", (0.0, 1.0), (0.1, 0.2, 0.3), 0.0, 1e-12, "meeting")
    assert taken.kind == "switch" and taken.taken
    assert list(taken.data) == ["from", "to", "tip", "joints", "residual_from", "residual_to", "transition"]
    refused = dataclasses.replace(taken, transition="refused", reason="off the meeting curve")
    assert refused.kind == "switch_refused" and not refused.taken and refused.data["reason"] == "off the meeting curve"


def test_optional_fields_are_left_out_of_the_payload() -> None:
    assert Lost(0.5, "lost").data == {}
    assert Lost(0.5, "lost", residual=1e-3).data == {"residual": 1e-3}
    assert Passage(1.0, "p", 1.0, 1.2, True).data == {"start": 1.0, "end": 1.2, "landed": True}
    assert Collision(1.0, "c", "post", 2, vector([0.0, 1.0])).data == {
        "obstacle": "post",
        "link": 2,
        "joints": [0.0, 1.0],
    }
    assert JointLimit(1.0, "j", 2, 1.7, -1.5, 1.5).kind == "joint_limit"


def test_a_violation_event_carries_the_verdict_entry() -> None:
    found = Violation("tracking", 1.0, 1.5, 2e-3, 10, "tip", 1e-9)
    event = ViolationFound.of(found)
    assert event.kind == "violation" and event.time == 1.0 and event.data == found.as_dict()


@settings(max_examples=50, deadline=None)
@given(
    st.floats(0.0, 1e4, allow_nan=False),
    st.floats(1e-3, 1e3, allow_nan=False),
    st.floats(0.1, 10.0, allow_nan=False),
    st.text(max_size=12),
)
def test_a_message_says_its_event_s_own_times_after_retiming(
    start: float, length: float, stretch: float, name: str
) -> None:
    """A message is written from its event's fields (events.Said): a retimed passage says its new
    start and end and a retimed transition its new duration, with nothing rewritten in its text
    (the regex rewriting retimed a passage's start but left its end as planned); names with braces,
    percent signs or 't = ... s' in them stay as given."""
    from xjac.resolve.timing import _moved

    end = start + length
    passage = Passage(
        start, said("fold passage ", name, " from ", When("start"), " to ", When("end", "{:.6f} s")), start, end, True
    )
    mapping = (np.array([0.0, 2e4]), np.array([0.0, 2e4 * stretch]))
    moved = _moved(passage, mapping)
    assert isinstance(moved, Passage)
    assert moved.message.startswith(f"fold passage {name} from t = {start * stretch:.6f} s to {end * stretch:.6f} s")
    assert moved.message.endswith(f"(planned t = {start:.6f} s; retimed)")
    transition = Switch(
        start,
        said("switch ", name, " at ", AT_TIME, " by a ", When("duration", "{:g} s"), " transition"),
        "a",
        "b",
        (),
        (),
        0.0,
        0.0,
        "transition",
        duration=length,
    )
    again = _moved(transition, mapping)
    assert again.message.startswith(f"switch {name} at t = {start * stretch:.6f} s by a {length * stretch:g} s")
    assert dataclasses.replace(passage, start=end).message.startswith(f"fold passage {name} from t = {end:.6f} s")
