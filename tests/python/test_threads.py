"""Runs release the GIL, and runs from threads give the serial results."""

import concurrent.futures
import threading
import time

import hbond

from conftest import small_scene


def tables(r):
    return {name: {k: (list(v) if v.dtype == object else v.tobytes()) for k, v in t.items()}
            for name, t in [("history", r.history), ("failures", r.failures), ("cells", r.cells)]}


def test_two_threads_give_the_serial_results():
    scenes = [small_scene(name="a"), small_scene(name="b", directions=120, axial_strain=0.03)]
    serial = [tables(hbond.run(s)) for s in scenes]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        for _ in range(2):
            threaded = [tables(r) for r in pool.map(hbond.run, scenes)]
            assert threaded == serial


def long_scene(shear_steps):
    """Every orientation of 720 (no mirror), many steps: a run long enough to time."""
    s = hbond.default_scene().to_dict()
    s["numerics"]["symmetry"] = "off"
    s["fabric"]["directions"] = 720
    s["stages"][1]["steps"] = shear_steps
    return s


def test_run_releases_the_gil():
    s = long_scene(3000)
    t0 = time.perf_counter()
    hbond.run(s)
    alone = time.perf_counter() - t0

    done = threading.Event()
    worker = threading.Thread(target=lambda: (hbond.run(s), done.set()))
    ticks = [time.perf_counter()]
    worker.start()
    while not done.is_set():
        time.sleep(0.001)
        ticks.append(time.perf_counter())
    worker.join()
    gaps = [b - a for a, b in zip(ticks, ticks[1:])]
    # With the GIL held, the main thread would stall for the whole run.
    assert alone > 0.1, f"the run is too short ({alone:.3f} s) to tell"
    assert max(gaps) < 0.5 * alone, f"the main thread stalled {max(gaps):.3f} s during a {alone:.3f} s run"


def test_ctrl_c_interrupts_a_run():
    import _thread
    import signal

    # A process started in the background inherits SIGINT ignored, and then
    # `interrupt_main` does nothing: install Python's handler for the test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_interrupts_a_run(_thread)
    finally:
        signal.signal(signal.SIGINT, previous)


def _ctrl_c_interrupts_a_run(_thread):

    # The full run would take about ten times the tenth of it.
    t0 = time.perf_counter()
    hbond.run(long_scene(2000))
    full = 10 * (time.perf_counter() - t0)
    # The signal lands well inside the run's loop (not while the scene is
    # being converted), where the binding polls for it every 0.1 s.
    timer = threading.Timer(min(0.4, 0.1 * full), _thread.interrupt_main)
    t0 = time.perf_counter()
    timer.start()
    try:
        hbond.run(long_scene(20000))
    except KeyboardInterrupt:
        interrupted = time.perf_counter() - t0
    else:
        raise AssertionError("the run was not interrupted")
    finally:
        timer.cancel()
    # Without the signal polling the run would finish first, then raise.
    assert interrupted < 0.3 * full, f"interrupted after {interrupted:.3f} s of a run of about {full:.3f} s"
