"""Messages counted per control step: what tells the recorder that a run is complete.

On the wall clock the controller may publish between the steps (the stale-input fallback,
stamped by the wall clock), so a topic can reach the step count before the last step's answer
has arrived. A message counts toward completion only once the state topic has a message of
the same header stamp: a step's answer, not the fallback's.

The state comes from one publisher, in the order published: a message's stamp that the state
has passed unmatched is forgotten (no state of it will come), and only the newest KEEP state
stamps are kept (an answer later than that is not counted), so the tally stays small however
long the run.
"""

from __future__ import annotations

from collections import deque

KEEP = 4096        # state stamps kept for answers still on their way: 20 s at 200 Hz


class StepTally:
    """Per topic, the messages whose stamp is one of the state topic's stamps."""

    def __init__(self, state_topic: str, topics: list[str]) -> None:
        self.state_topic = state_topic
        self.steps: set[int] = set()                  # the newest KEEP state stamps [ns]
        self.order: deque[int] = deque()              # ... oldest first
        self.on_step = dict.fromkeys(topics, 0)
        self.waiting: dict[str, set[int]] = {t: set() for t in topics}   # not yet steps

    def add(self, topic: str, stamp_ns: int | None) -> None:
        """Count a message of ``topic``; one without a stamp counts as a step's."""
        if topic == self.state_topic and stamp_ns is not None and stamp_ns not in self.steps:
            self.steps.add(stamp_ns)
            self.order.append(stamp_ns)
            if len(self.order) > KEEP:
                self.steps.discard(self.order.popleft())
            for other, stamps in self.waiting.items():
                if stamp_ns in stamps:
                    self.on_step[other] += 1
                # the state has passed them: no state of theirs will come (a few at a time)
                stamps -= {stamp for stamp in stamps if stamp <= stamp_ns}
        if topic not in self.on_step:
            return
        if stamp_ns is None or stamp_ns in self.steps:
            self.on_step[topic] += 1
        else:
            self.waiting[topic].add(stamp_ns)

    def complete(self, expected: int) -> bool:
        return all(n >= expected for n in self.on_step.values())
