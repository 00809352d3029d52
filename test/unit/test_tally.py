"""The recorder's completion count: a step's answers, not the fallback's messages between steps."""

from quad_ftc_ros.bags.tally import KEEP, StepTally

STATE, EFFORT = '/quad/odom', '/quad/control_effort'
STEP = 5_000_000


def test_messages_stamped_between_the_steps_do_not_complete_a_run():
    tally = StepTally(STATE, [STATE, EFFORT])
    for k in range(3):
        tally.add(STATE, k * STEP)
        tally.add(EFFORT, k * STEP)
    tally.add(STATE, 3 * STEP)
    tally.add(EFFORT, 3 * STEP + 1_234_567)       # the fallback, on the wall clock
    assert tally.on_step == {STATE: 4, EFFORT: 3}
    assert not tally.complete(4)
    tally.add(EFFORT, 3 * STEP)                   # the last step's answer
    assert tally.complete(4)


def test_an_answer_that_arrives_before_its_state_counts_when_the_state_arrives():
    tally = StepTally(STATE, [STATE, EFFORT])
    tally.add(EFFORT, STEP)
    assert tally.on_step[EFFORT] == 0
    tally.add(STATE, STEP)
    assert tally.on_step == {STATE: 1, EFFORT: 1} and tally.complete(1)


def test_the_state_topic_defines_the_steps_even_when_it_is_not_counted():
    tally = StepTally(STATE, [EFFORT])
    tally.add(EFFORT, STEP)
    tally.add(STATE, STEP)
    tally.add(STATE, STEP)                        # a repeated stamp is one step
    assert tally.on_step == {EFFORT: 1} and tally.complete(1) and not tally.complete(2)


def test_messages_without_a_stamp_count_as_they_come():
    tally = StepTally(STATE, [STATE, EFFORT])
    tally.add(STATE, None)
    tally.add(EFFORT, None)
    assert tally.complete(1)


def test_the_tally_stays_small_however_long_the_run():
    tally = StepTally(STATE, [STATE, EFFORT])
    for k in range(100_000):
        tally.add(STATE, k * STEP)
        tally.add(EFFORT, k * STEP)
        if k % 10 == 0:
            tally.add(EFFORT, k * STEP + 1_000)          # a fallback between the steps
    assert tally.complete(100_000) and tally.on_step[EFFORT] == 100_000
    assert len(tally.steps) == KEEP and sum(len(w) for w in tally.waiting.values()) <= 1
    # an answer that comes after a fallback stamped later than it still counts
    tally.add(STATE, 200_000 * STEP)
    tally.add(EFFORT, 200_000 * STEP + 2_000_000)       # the fallback, before the answer
    tally.add(EFFORT, 200_000 * STEP)
    assert tally.on_step[EFFORT] == 100_001
    tally.add(EFFORT, 200_001 * STEP + 2_000_000)       # ... and before its state
    tally.add(EFFORT, 200_001 * STEP)
    tally.add(STATE, 200_001 * STEP)
    assert tally.on_step[EFFORT] == 100_002
