"""Marker events: one event per showing, only after the hold time."""

from __future__ import annotations

import pytest

from virtual_borders.errors import ConfigError
from virtual_borders.interaction.events import Event
from virtual_borders.interaction.markers import MarkerEventConfig, MarkerEventDecoder

DT = 1 / 15


def _feed(decoder: MarkerEventDecoder, seen: list[set[Event]]) -> list[tuple[int, Event]]:
    out = []
    for i, cards in enumerate(seen):
        out += [(i, e) for e in decoder.update(i * DT, cards)]
    return out


def test_event_after_the_hold_time_only() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=1.0, gap_s=0.3))
    events = _feed(decoder, [{Event.NEXT}] * 40)
    assert events == [(15, Event.NEXT)]  # 15 frames of 1/15 s after the first sighting


def test_shorter_showing_makes_nothing() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=1.0, gap_s=0.3))
    assert _feed(decoder, [{Event.PREVIOUS}] * 14 + [set()] * 20 + [{Event.PREVIOUS}] * 14) == []


def test_short_dropouts_do_not_end_a_showing() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=1.0, gap_s=0.3))
    stream = ([{Event.NEXT}] * 3 + [set()] * 3) * 6  # gaps of 0.2 s < gap_s
    events = _feed(decoder, stream)
    assert [e for _, e in events] == [Event.NEXT]
    # counted from the first sighting: the first frame showing the card at or after 1 s
    # (frame 15 is in a gap, frame 18 shows it again)
    assert events[0][0] == 18


def test_showing_again_after_taking_the_card_away() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=0.5, gap_s=0.2))
    stream = [{Event.NEXT}] * 12 + [set()] * 4 + [{Event.NEXT}] * 12
    assert [i for i, _ in _feed(decoder, stream)] == [8, 24]


def test_both_cards_independent() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=0.5, gap_s=0.2))
    stream = [{Event.NEXT}] * 4 + [{Event.NEXT, Event.PREVIOUS}] * 10
    assert _feed(decoder, stream) == [(8, Event.NEXT), (12, Event.PREVIOUS)]


def test_reset_forgets_showings() -> None:
    decoder = MarkerEventDecoder(MarkerEventConfig(hold_s=0.5, gap_s=0.2))
    _feed(decoder, [{Event.NEXT}] * 5)
    assert decoder.showing_since(Event.NEXT) == 0.0
    decoder.reset()
    assert decoder.showing_since(Event.NEXT) is None


@pytest.mark.parametrize("hold, gap", [(0.0, 0.0), (1.0, 1.0), (1.0, -0.1)])
def test_bad_timing_refused(hold: float, gap: float) -> None:
    with pytest.raises(ConfigError):
        MarkerEventConfig(hold_s=hold, gap_s=gap)
