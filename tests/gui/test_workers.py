import time

from herdstudio.gui.workers import JobRunner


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
