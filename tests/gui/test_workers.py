import time

import shiboken6

from herdstudio.gui.workers import Job, JobRunner


def test_job_result_arrives_on_gui_thread(qtbot):
    runner = JobRunner()
    results = []

    def work(progress):
        for i in range(3):
            progress(i, 3)
        return 42

    with qtbot.waitSignal(runner.finished, timeout=5000):
        runner.run("answer", work, results.append)
    assert results == [42]


def test_cancel_stops_job(qtbot):
    runner = JobRunner()
    results = []

    def slow(progress):
        for i in range(1000):
            progress(i, 1000)
            time.sleep(0.01)
        return "done"

    with qtbot.waitSignal(runner.finished, timeout=5000):
        runner.run("slow", slow, results.append)
        qtbot.wait(50)
        runner.cancel("slow")
    assert results == []
    assert not runner.is_running()


def test_a_job_whose_receivers_are_gone_ends_without_an_error(qtbot):
    seen = []
    job = Job("late", lambda progress: seen.append(progress(1, 2)) or "result")
    shiboken6.delete(job.signals)  # what Qt does to it when the application shuts down
    job.run()  # raised "Signal source has been deleted" in the pool thread before
    assert job.ended.is_set() and not seen  # its progress report stopped the work


def test_a_job_reports_its_result_and_progress_as_usual(qtbot):
    job = Job("quick", lambda progress: (progress(1, 1), "done")[1])
    results, steps = [], []
    job.signals.done.connect(results.append)
    job.signals.progress.connect(lambda d, t: steps.append((d, t)))
    job.run()
    assert results == ["done"] and steps == [(1, 1)] and job.ended.is_set()
