"""Long calls release the GIL and honour Ctrl-C."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

import fqi_cmac

LONG_RUN = textwrap.dedent(
    """
    import sys, time, fqi_cmac
    print("ready", flush=True)
    started = time.monotonic()
    try:
        fqi_cmac.fitted_q_iteration({what})
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", time.monotonic() - started, flush=True)
    """
)


# A process started from one that ignores SIGINT (a shell's background job does) inherits the
# ignore, and Python then installs no KeyboardInterrupt handler; the child restores it, as an
# interactive interpreter has it, so that the test does not depend on how it was started.
RESTORE_CTRL_C = "import signal; signal.signal(signal.SIGINT, signal.default_int_handler)\n"


def interrupt_after(code: str, delay: float) -> tuple[int, str, float]:
    proc = subprocess.Popen(
        [sys.executable, "-c", RESTORE_CTRL_C + code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(delay)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, out + err, time.monotonic() - sent


def test_ctrl_c_interrupts_a_long_run_within_a_second():
    # The acrobot experiment's run takes minutes; Ctrl-C must end it at once.
    code, output, waited = interrupt_after(LONG_RUN.format(what='"acrobot"'), 1.5)
    assert code == 3 and "interrupted" in output, output
    assert waited < 1.5, waited


def test_ctrl_c_interrupts_offline_fqi():
    code = textwrap.dedent(
        """
        import sys, numpy as np, fqi_cmac
        rng = np.random.default_rng(0)
        n = 50_000
        s = rng.uniform(-1, 1, (n, 2)); ns = rng.uniform(-1, 1, (n, 2))
        data = dict(states=s, actions=rng.integers(0, 2, n), rewards=-np.ones(n),
                    next_states=ns, statuses=np.zeros(n, dtype=np.int64))
        learner = fqi_cmac.ACMAC(fqi_cmac.TileCoder.car_on_hill())
        print("ready", flush=True)
        try:
            fqi_cmac.fitted_q_iteration_offline(learner, data, n_iterations=1_000_000)
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(3)
        """
    )
    rc, output, waited = interrupt_after(code, 1.0)
    assert rc == 3 and "interrupted" in output, output
    assert waited < 1.5, waited


def test_long_calls_release_the_gil():
    # A Python thread keeps counting while a fit runs in another thread.
    coder = fqi_cmac.TileCoder.acrobot()
    learner = fqi_cmac.ACMAC(coder, n_duplicates=200)
    rng = np.random.default_rng(0)
    n = 20_000
    s = rng.uniform([-3, -3, -12, -28], [3, 3, 12, 28], (n, 4))
    a, y = rng.integers(0, 3, n), rng.normal(size=n)
    ticks = 0
    stop = threading.Event()

    def count():
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=count)
    t.start()
    started = time.monotonic()
    learner.fit(s, a, y)
    elapsed = time.monotonic() - started
    stop.set()
    t.join()
    assert elapsed > 0.05
    assert ticks >= 10, (ticks, elapsed)  # the thread ran during the fit


def test_ctrl_c_interrupts_a_long_fit_and_keeps_the_learner():
    # 40,000 acrobot patterns, each presented 2,000 times: 80 million LMS updates, seconds of
    # fitting. Ctrl-C ends the call at once and the learner keeps its weights from before.
    code = textwrap.dedent(
        """
        import sys, numpy as np, fqi_cmac
        rng = np.random.default_rng(0)
        n = 40_000
        s = rng.uniform([-3, -3, -12, -28], [3, 3, 12, 28], (n, 4))
        a, y = rng.integers(0, 3, n), rng.normal(size=n)
        learner = fqi_cmac.CMAC(fqi_cmac.TileCoder.acrobot(), n_duplicates=2_000)
        learner.fit(s[:100], a[:100], y[:100])
        before = learner.weights
        print("ready", flush=True)
        try:
            learner.fit(s, a, y)
        except KeyboardInterrupt:
            same = np.array_equal(learner.weights, before)
            print("interrupted", "unchanged" if same else "changed", flush=True)
            sys.exit(3)
        print("finished", flush=True)
        """
    )
    rc, output, waited = interrupt_after(code, 0.5)
    assert rc == 3 and "interrupted unchanged" in output, output
    assert waited < 1.0, waited
