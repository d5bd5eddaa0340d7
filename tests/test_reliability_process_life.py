"""Process life: workers die with their campaign, and Ctrl-C to the process group stops a
campaign with exit status 130, keeps what is stored and prints the command that resumes it.

Each test runs a campaign in its own session (process group) and signals only that group."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX process groups")

ROOT = Path(__file__).resolve().parents[1]

HANGING = '''
import os
import time
from pathlib import Path

MARKS = Path(__file__).with_name("marks")


class Hang:
    """Writes its pid when it is asked for an action, then sleeps for ever."""

    def __init__(self, env):
        self.env = env

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        MARKS.mkdir(exist_ok=True)
        (MARKS / str(os.getpid())).write_text("")
        time.sleep(10_000)
        return self.env.unwrapped.trim_action(), state
'''


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return True


def _wait_for(pred, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.2)
    return pred()


def _default_sigint() -> None:
    """In the child before exec: SIGINT at its default, as in a terminal. A test suite run as
    a background job of a non-interactive shell inherits SIGINT ignored, and a Python started
    with SIGINT ignored never turns a Ctrl-C into KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _campaign(tmp_path: Path, argv: list[str]) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{tmp_path}"}
    return subprocess.Popen([sys.executable, "-m", "ftfc_gym.cli.main", *argv], cwd=tmp_path,
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, preexec_fn=_default_sigint)


@pytest.mark.slow
def test_workers_die_when_the_campaign_is_killed(tmp_path):
    """Regression: SIGKILL to the parent while a worker hung in predict left the workers
    sleeping for ever."""
    (tmp_path / "hang_pol.py").write_text(HANGING)
    proc = _campaign(tmp_path, ["evaluate", "--policy", "hang_pol:Hang", "--episodes", "2",
                                "--workers", "2", "--calm", "--json",
                                str(tmp_path / "r.json")])
    marks = tmp_path / "marks"
    try:
        assert _wait_for(lambda: marks.is_dir() and len(list(marks.iterdir())) == 2, 120), \
            proc.communicate(timeout=5)
        workers = [int(p.name) for p in marks.iterdir()]
        assert all(_alive(w) for w in workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        assert _wait_for(lambda: not any(_alive(w) for w in workers), 15), workers
    finally:
        try:  # whatever is left of the campaign's own process group
            os.killpg(proc.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        proc.communicate(timeout=30)


@pytest.mark.slow
def test_ctrl_c_to_the_group_stops_with_130_and_the_resume_command(tmp_path):
    argv = ["compare", "--policies", "zero,conventional", "--scenarios", "nominal", "--out",
            str(tmp_path / "out"), "--calm", "--workers", "2", "--env-kwargs",
            '{"duration_s": 900}']
    proc = _campaign(tmp_path, argv)
    try:
        # the workers are flying once their JSBSim plants exist: give them a moment
        assert _wait_for(lambda: (tmp_path / "out" / ".ftfc-gym.lock").exists(), 120)
        time.sleep(3.0)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume with: ftfc-gym compare --policies" in err, err
    assert "Traceback" not in err.split("interrupted")[-1]
    assert not (tmp_path / "out" / "results.json").exists()


def test_a_worker_ignores_ctrl_c_from_its_first_instruction():
    """Regression: a Ctrl-C sent to the process group while a spawned worker still imported
    (before it ignored SIGINT itself) ended it with a KeyboardInterrupt traceback on the
    campaign's stderr; under load that window lasts seconds."""
    import multiprocessing

    from ftfc_gym.evaluation import backends

    worker = backends._Worker(multiprocessing.get_context("spawn"))
    try:
        os.kill(worker.proc.pid, signal.SIGINT)  # at once: the worker is still starting
        time.sleep(1.5)
        assert worker.proc.is_alive()
    finally:
        worker.stop()


def test_a_ctrl_c_while_a_worker_starts_still_stops_the_campaign():
    """Regression: the parent ignored SIGINT while it started a worker, so a Ctrl-C that
    arrived then was lost and the campaign flew on."""
    from ftfc_gym.evaluation import backends

    class _SignalledWhileStarting:
        def start(self) -> None:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)

    # Python's own Ctrl-C handler, whatever this process inherited (see _default_sigint)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            backends._start_with_sigint_blocked(_SignalledWhileStarting())
            time.sleep(0.5)  # the interrupt is raised here at the latest
    finally:
        signal.signal(signal.SIGINT, previous)
