"""pipeline.progress: rate and time-left arithmetic, throttling, the final line, whole lines."""

from __future__ import annotations

from types import SimpleNamespace

from pipeline.progress import Progress, duration, elapsed, plural, rate_text
from pipeline.vision.detector import TrainingProgress


class Clock:
    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def reporter(total: int, what: str = "align epoch 1/2", unit: str = "batch", **kwargs):
    clock, lines = Clock(), []
    return Progress(total, what, lines.append, unit=unit, clock=clock, **kwargs), clock, lines


def test_rate_and_time_left():
    progress, clock, lines = reporter(250)
    for _ in range(120):
        clock.now += 1.4          # 0.714 batch/s; a line once 30 s passed since the last
        progress.update()
    assert lines == [f"align epoch 1/2: {n}/250 batches, 0.71 batch/s, {left} left"
                     for n, left in [(22, "6 min"), (44, "5 min"), (66, "5 min"), (88, "4 min"), (110, "4 min")]]
    assert abs(progress.rate(clock.now) - 120 / 168) < 1e-9
    assert abs(progress.seconds_left(clock.now) - 130 * 168 / 120) < 1e-6
    assert progress.line(clock.now) == "align epoch 1/2: 120/250 batches, 0.71 batch/s, 4 min left"


def test_throttled_to_every_s():
    progress, clock, lines = reporter(10_000, every_s=30)
    for _ in range(800):
        clock.now += 0.125        # 100 s of updates: lines at 30, 60 and 90 s
        progress.update()
    assert len(lines) == 3
    assert [line.split(":")[1].split(",")[0] for line in lines] == [" 240/10000 batches", " 480/10000 batches",
                                                                   " 720/10000 batches"]
    progress, clock, lines = reporter(100, every_s=30)
    clock.now += 29.9
    progress.update(10)
    assert lines == []             # nothing before every_s has passed


def test_final_line_once_when_the_total_is_reached():
    progress, clock, lines = reporter(250)
    clock.now += 351
    progress.update(250)
    progress.close()
    progress.update()              # after the end: ignored
    assert lines == ["align epoch 1/2: 250/250 batches in 5 min 51 s, 0.71 batch/s"]


def test_close_before_the_total_and_nothing_done():
    progress, clock, lines = reporter(40, what="scenes", unit="task")
    clock.now += 120
    progress.update(3)
    progress.close()
    progress.close()
    assert lines == ["scenes: 3/40 tasks, 1.50 task/min, 25 min left", "scenes: 3/40 tasks in 2 min 0 s, 1.50 task/min"]
    progress, clock, lines = reporter(40)
    progress.close()
    assert lines == []
    with reporter(10, final=False)[0] as quiet:
        quiet.update(10)
    assert quiet.done == 10


def test_a_callback_of_done_of_total():
    progress, clock, lines = reporter(0, what="grasp", unit="task")
    for done in (2, 4, 6, 8, 10):      # fan_out's progress(done, total)
        clock.now += 40
        progress.reached(done, 10)
    assert lines[0] == "grasp: 2/10 tasks, 3.00 task/min, 3 min left"
    assert lines[-1] == "grasp: 10/10 tasks in 3 min 20 s, 3.00 task/min"
    assert len(lines) == 5


def test_whole_lines_only():
    progress, clock, lines = reporter(5000, what="ours-test: answering", unit="question")
    for _ in range(5000):
        clock.now += 0.05
        progress.update()
    assert lines and all("\r" not in line and "\n" not in line for line in lines)
    assert lines[-1] == "ours-test: answering: 5000/5000 questions in 4 min 10 s, 20.0 question/s"


def test_formatting():
    assert plural("batch") == "batches" and plural("task") == "tasks" and plural("epoch") == "epochs"
    assert plural("question") == "questions"
    assert duration(44.2) == "45 s" and duration(61) == "2 min" and duration(4800) == "1 h 20 min"
    assert elapsed(351) == "5 min 51 s" and elapsed(7260) == "2 h 1 min"
    assert rate_text(12.34, "batch") == "12.3 batch/s" and rate_text(0.05, "task") == "3.00 task/min"


def test_detector_callbacks_report_batches_and_epochs():
    clock, lines = Clock(), []
    progress = TrainingProgress(lines.append, epochs=3, clock=clock)
    trainer = SimpleNamespace(train_loader=[None] * 100, epochs=3, epoch=0)
    for epoch in range(3):
        trainer.epoch = epoch
        progress.on_train_epoch_start(trainer)
        for _ in range(100):
            clock.now += 0.5
            progress.on_train_batch_end(trainer)
        progress.on_train_epoch_end(trainer)
        clock.now += 10                           # validation
        progress.on_fit_epoch_end(trainer)
    progress.on_train_end(trainer)
    assert lines[0] == "detector epoch 1/3: 60/100 batches, 2.00 batch/s, 20 s left"
    assert "detector: 1/3 epochs, 1.00 epoch/min, 2 min left" in lines
    assert lines[-1] == "detector: 3/3 epochs in 3 min 0 s, 1.00 epoch/min"
    assert not any("100/100 batches" in line for line in lines)    # the epochs' line reports the epoch's end
