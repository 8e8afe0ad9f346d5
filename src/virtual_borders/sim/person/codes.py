"""Making blink codes (or pressing buttons) and watching the LED for the answer.

A code is the pointer schedule of :func:`~virtual_borders.interaction.events.blink_schedule`
(a lead-in with the dot on, then the off-pulses), with the person's timing jitter and, for
novices, the odd wrong pulse count. Once it is made the person watches the LED: when it shows
the state the code should lead to, they act on it ``reaction_time_s`` later; when it has not
changed ``repeat_after_s`` after the code, they make the code again. Times in seconds; the
person's habits are :class:`~virtual_borders.sim.person.tuning.CodeTuning`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from virtual_borders.interaction.events import Event, blink_schedule
from virtual_borders.interaction.feedback import TeachingState
from virtual_borders.sim.person.profile import PersonProfile

__all__ = ["AFTER", "Code", "CodeMaker", "CodeStep"]

#: The state the LED should show after each code, by the state it was made in.
AFTER: dict[tuple[TeachingState, Event], TeachingState] = {
    (TeachingState.START, Event.NEXT): TeachingState.RECORD,
    (TeachingState.RECORD, Event.NEXT): TeachingState.KEEP_OFF,
    (TeachingState.KEEP_OFF, Event.NEXT): TeachingState.START,
    (TeachingState.RECORD, Event.PREVIOUS): TeachingState.START,
    (TeachingState.KEEP_OFF, Event.PREVIOUS): TeachingState.RECORD,
}


@dataclass
class Code:
    """One code being made: the event, the LED state expected after it, the pointer
    schedule ((dot on?, duration s) pairs) and when it began (s)."""

    event: Event
    expect: TeachingState
    schedule: list[tuple[bool, float]]
    started_s: float
    waiting_since_s: float | None = None
    pressed: bool = False
    repeats: int = 0
    total_s: float = field(init=False)

    def __post_init__(self) -> None:
        self.total_s = sum(d for _, d in self.schedule)


@dataclass(frozen=True, slots=True)
class CodeStep:
    """What the code does at one instant: the pointer on?, buttons pressed, the code if
    the LED has just been seen to answer it, and whether it was just made again."""

    pointer_on: bool
    buttons: tuple[Event, ...] = ()
    acknowledged: Code | None = None
    repeated: bool = False


class CodeMaker:
    """The person's codes: :meth:`start` one, then :meth:`step` every frame."""

    def __init__(self, profile: PersonProfile, rng: np.random.Generator) -> None:
        self.profile = profile
        self.rng = rng
        self.active: Code | None = None
        #: Every code started: (time s, event, pulses or 0 for a button).
        self.codes: list[tuple[float, Event, int]] = []
        self._ack_s: float | None = None

    def start(self, now_s: float, event: Event, expect: TeachingState, repeats: int = 0) -> None:
        """Begin a code for ``event`` at ``now_s``; ``expect`` is the LED state that answers it."""
        p, cfg = self.profile, self.profile.blink
        n = self._pulse_count(event)
        extra = p.tuning.code.lead_in_extra_s
        schedule: list[tuple[bool, float]] = [(True, cfg.lead_in_s + extra)]
        if not p.uses_buttons:
            nominal = blink_schedule(event, cfg)
            pulse = nominal[0][1]
            gap = nominal[1][1] if len(nominal) > 2 else cfg.on_nominal_s
            for i in range(n):
                schedule.append((False, self._jitter(pulse, cfg.off_min_s, cfg.off_max_s)))
                last = i == n - 1
                on = nominal[-1][1] if last else self._jitter(gap, cfg.on_min_s, cfg.on_max_s)
                schedule.append((True, on))
        self.active = Code(event, expect, schedule, now_s, repeats=repeats)
        self._ack_s = None
        self.codes.append((now_s, event, 0 if p.uses_buttons else n))

    def _pulse_count(self, event: Event) -> int:
        """The pulses the person makes: right, or (``miscount_rate``) a count that means
        nothing to the decoder."""
        p, cfg = self.profile, self.profile.blink
        n = cfg.pulses(event)
        if p.uses_buttons or self.rng.random() >= p.miscount_rate:
            return n
        meaning = (cfg.pulses(Event.PREVIOUS), cfg.pulses(Event.NEXT))
        t = p.tuning.code
        tries = (n + d for d in t.wrong_counts)
        wrong = [k for k in tries if k >= 1 and k not in meaning] or [n + t.wrong_fallback]
        return int(self.rng.choice(wrong))

    def _jitter(self, nominal: float, lo: float, hi: float) -> float:
        if self.profile.blink_jitter_s == 0:
            return nominal
        value = nominal + self.profile.blink_jitter_s * float(self.rng.standard_normal())
        margin = self.profile.tuning.code.jitter_margin_s
        return min(max(value, lo + margin), hi - margin)

    def in_schedule(self, now_s: float) -> bool:
        """Whether the active code's pointer schedule is still being made at ``now_s``."""
        code = self.active
        return code is not None and now_s - code.started_s < code.total_s

    def step(self, now_s: float, shown: TeachingState) -> CodeStep:
        """Advance the active code to ``now_s`` with the LED showing ``shown``."""
        code = self.active
        assert code is not None
        elapsed = now_s - code.started_s
        total = 0.0
        for on, duration in code.schedule:
            total += duration
            if elapsed < total:
                return CodeStep(on)
        buttons: tuple[Event, ...] = ()
        if self.profile.uses_buttons and not code.pressed:
            code.pressed = True
            buttons = (code.event,)
        if code.waiting_since_s is None:
            code.waiting_since_s = now_s
        if shown is code.expect:
            if self._ack_s is None:
                self._ack_s = now_s
            if now_s - self._ack_s >= self.profile.reaction_time_s:
                self.active, self._ack_s = None, None
                return CodeStep(True, buttons, acknowledged=code)
        elif now_s - code.waiting_since_s >= self.profile.repeat_after_s:
            self.start(now_s, code.event, code.expect, repeats=code.repeats + 1)
            return CodeStep(True, buttons, repeated=True)
        return CodeStep(True, buttons)
