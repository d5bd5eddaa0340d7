"""Execution back ends: in this process, a local pool of worker processes, or a Ray cluster.

Each runs :func:`execute_payload` on plain-JSON payloads (``{"job": ..., "sys_path": [...],
"timeout_s": ...}``) and hands each result dictionary to a callback as soon as it arrives, so
the caller can write it to disk before the next one. A result is ``{"ok": record}`` or
``{"kind": "error" | "crashed" | "timeout", "error": "...", "traceback": "..."}``.

One bad episode never takes the others down:

* an exception inside the episode is caught in the worker (``kind="error"``);
* a worker process that dies (``os._exit``, a segfault, the OOM killer) is replaced by a fresh
  one; its episode is reported with the exit status (``kind="crashed"``) and the others go on;
* an episode that runs past its wall-time limit (``timeout_s``) has its worker killed and
  replaced (``kind="timeout"``).

Workers die with their parent: a local worker ends when the campaign process ends, however
it ends (:func:`_die_with_parent`), so a ``predict`` that hangs never outlives a killed
campaign. Workers ignore SIGINT: Ctrl-C, which a terminal sends to the whole process group,
reaches the parent, which stops the workers and keeps what has finished.

The same holds on Ray (a crashed or cancelled task is reported, the others go on). In this
process (:func:`run_inline`, one worker) exceptions are caught but a crash ends the process
and a blocking policy cannot be stopped: use two or more workers for untrusted policies. Ray is
imported lazily, only by :func:`run_ray`.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from multiprocessing import resource_tracker
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from ftfc_gym.errors import UserInputError

__all__ = ["RAY_CONNECT_TIMEOUT_S", "RAY_INIT_TIMEOUT_S", "ResultCallback", "check_ray_address",
           "execute_payload", "reap_local_ray", "run_inline", "run_local", "run_ray"]

ResultCallback = Callable[[int, dict[str, Any]], None]
"""Called with (payload index, result dictionary) for every finished payload."""

_POLL_S = 0.5  # how often the parent looks at the clocks of running episodes, s


def _extend_sys_path(paths: Sequence[str]) -> None:
    for p in paths:
        if p not in sys.path:
            sys.path.append(p)


def execute_payload(payload: dict[str, Any]) -> dict[str, Any]:
    """Fly one job (``payload["job"]``, an :class:`EvaluationJob` dict) in this process.

    Returns ``{"ok": <EpisodeRecord dict>}`` or, if anything but an interrupt was raised,
    ``{"kind": "error", "error": "<type>: <message>", "traceback": "..."}``.
    """
    _extend_sys_path(payload.get("sys_path", ()))
    from ftfc_gym.evaluation.episode import fly_episode
    from ftfc_gym.evaluation.records import EvaluationJob

    try:
        job = EvaluationJob.from_dict(payload["job"])
        record = fly_episode(job, keep_trajectory=job.keep_trajectory)
        return {"ok": record.to_dict()}
    except Exception as exc:  # noqa: BLE001 - reported to the parent with its traceback
        return {"kind": "error", "error": f"{type(exc).__name__}: {exc}",
                "traceback": traceback.format_exc()}


def _crashed(exitcode: int | None) -> dict[str, Any]:
    if exitcode is not None and exitcode < 0:
        try:
            how = f"killed by signal {signal.Signals(-exitcode).name}"
        except ValueError:
            how = f"killed by signal {-exitcode}"
    else:
        how = f"exit status {exitcode}"
    return {"kind": "crashed", "traceback": "",
            "error": f"the worker process died during the episode ({how}); the pool was "
                     "rebuilt and the other episodes went on"}


def _timed_out(limit: float) -> dict[str, Any]:
    return {"kind": "timeout", "traceback": "",
            "error": f"the episode ran past its wall-time limit of {limit:g} s and was "
                     "stopped (set the limit with --episode-timeout)"}


def run_inline(payloads: Sequence[dict[str, Any]], on_result: ResultCallback) -> None:
    """Run the payloads one after the other in this process (no isolation, no time limit)."""
    for i, p in enumerate(payloads):
        on_result(i, execute_payload(p))


# ------------------------------------------------------------------------------ local pool
_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_WATCH_S = 1.0  # how often a worker checks that its parent is alive, s


def _die_with_parent(parent_pid: int) -> None:
    """End this worker when the campaign process that started it dies, however it dies
    (SIGKILL included): on Linux the kernel sends SIGKILL on the parent's death
    (``prctl(PR_SET_PDEATHSIG)``); everywhere a daemon thread checks the parent every
    :data:`_WATCH_S` s (it also catches a parent that died before the ``prctl``)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(_WATCH_S)
            if os.getppid() != parent_pid:
                os._exit(1)

    threading.Thread(target=watch, name="ftfc-gym-parent-watch", daemon=True).start()


def _worker_main(conn: Connection, sys_path: Sequence[str], parent_pid: int = 0) -> None:
    # The parent owns Ctrl-C: it stops the workers and keeps what has finished. The worker
    # starts with SIGINT blocked (see _start_with_sigint_blocked): ignoring it discards one sent
    # while the interpreter imported, then it may be unblocked.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    if parent_pid:
        _die_with_parent(parent_pid)
    _extend_sys_path(sys_path)
    _quiet_plant_warnings()
    # JSBSim prints a banner on stdout when an FDM is created; a worker's stdout is not the
    # user's output (results come back through the pipe), so send it to the null device.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)
    while True:
        try:
            payload = conn.recv()
        except EOFError:
            return
        if payload is None:
            return
        conn.send(execute_payload(payload))


def _start_with_sigint_blocked(proc: Any) -> None:
    """Start ``proc`` so that a Ctrl-C cannot end it before :func:`_worker_main` ignores
    SIGINT, and so that the parent loses no Ctrl-C meanwhile. SIGINT is blocked in this
    thread across ``proc.start()``: the spawned interpreter inherits the mask, so a SIGINT sent
    to the process group while it still imports stays pending until :func:`_worker_main`
    ignores SIGINT (which discards it) and unblocks it; the parent's own SIGINT is delivered
    when the mask is restored (or at once, to another thread), so the parent still stops. The
    parent owns Ctrl-C. Only the main thread gets SIGINT handlers, so elsewhere the worker
    starts as it is."""
    if (threading.current_thread() is not threading.main_thread()
            or not hasattr(signal, "pthread_sigmask")):
        proc.start()
        return
    # Starting the resource tracker unblocks SIGINT in this thread (the standard library
    # blocks and then unblocks it around its own spawn), so start it before the mask is set.
    resource_tracker.ensure_running()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        proc.start()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


class _Worker:
    """One worker process and the payload it is flying."""

    def __init__(self, ctx: Any) -> None:
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(child, list(sys.path), os.getpid()),
                                daemon=True)
        _start_with_sigint_blocked(self.proc)
        child.close()
        self.index: int | None = None
        self.deadline = float("inf")
        self.limit = 0.0

    def give(self, index: int, payload: dict[str, Any]) -> None:
        self.index = index
        self.limit = float(payload.get("timeout_s") or 0.0)
        self.deadline = time.monotonic() + self.limit if self.limit > 0 else float("inf")
        self.conn.send(payload)

    def stop(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(timeout=10.0)
        self.conn.close()


def _answer(w: _Worker, ready: Sequence[Any], now: float) -> dict[str, Any] | None:
    """The result of the payload ``w`` is flying, if there is one at time ``now`` (monotonic
    clock, s): its answer, a crash (the process died without one) or a time-out; ``None``
    while it is still flying. ``ready``: what :func:`multiprocessing.connection.wait`
    returned."""
    if w.conn in ready or w.proc.sentinel in ready:
        result: dict[str, Any] | None = None
        try:
            if w.conn.poll():
                result = w.conn.recv()
        except (EOFError, OSError):
            result = None
        if result is None:  # the process died without an answer
            w.proc.join(timeout=10.0)
            result = _crashed(w.proc.exitcode)
        return result
    if now > w.deadline:
        return _timed_out(w.limit)
    return None


def run_local(payloads: Sequence[dict[str, Any]], workers: int, on_result: ResultCallback
              ) -> None:
    """Run the payloads on ``workers`` worker processes (``spawn`` start method: a fresh
    interpreter per worker, the same on Linux, macOS and Windows), one episode at a time
    each. A worker that dies or passes its payload's ``timeout_s`` is replaced (see the
    module docstring).

    On ``KeyboardInterrupt`` (or any error in ``on_result``) the workers are killed before
    the exception propagates; results already passed to ``on_result`` are kept by the caller.
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    ctx = multiprocessing.get_context("spawn")
    queue = list(enumerate(payloads))[::-1]
    pool: list[_Worker] = []
    try:
        pool = [_Worker(ctx) for _ in range(min(workers, len(queue)))]
        for w in pool:
            w.give(*queue.pop())
        while any(w.index is not None for w in pool):
            busy = [w for w in pool if w.index is not None]
            ready = wait([w.conn for w in busy] + [w.proc.sentinel for w in busy],
                         timeout=_POLL_S)
            now = time.monotonic()
            for k, w in enumerate(pool):
                if w.index is None:
                    continue
                result = _answer(w, ready, now)
                if result is None:
                    continue
                index = w.index
                w.index = None
                if result.get("kind") in ("crashed", "timeout"):
                    w.stop()
                    pool[k] = w = _Worker(ctx)
                on_result(index, result)
                if queue:
                    w.give(*queue.pop())
        for w in pool:
            try:
                w.conn.send(None)
            except OSError:
                pass
    finally:
        for w in pool:
            w.stop()


# ------------------------------------------------------------------------------ Ray
RAY_CONNECT_TIMEOUT_S = 3.0
"""How long the address check waits for a TCP connection and for the server's first HTTP/2
frame, s (Ray's own wait is about 20 s, and longer for a server that is not Ray's)."""
RAY_INIT_TIMEOUT_S = 60.0
"""How long ``ray.init`` may take to connect to a cluster at an address, s (project bound; a
local cluster, ``address=None``, is not bounded)."""

_H2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0])
"""The HTTP/2 client connection preface followed by an empty SETTINGS frame (RFC 9113 3.4)."""
_H2_SETTINGS = 4  # frame type of SETTINGS (RFC 9113 6.5)


def _answers_grpc(host: str, port: int, timeout_s: float) -> str | None:
    """``None`` when the server at ``host:port`` speaks HTTP/2, as Ray's gRPC servers do (the
    GCS and the Ray client server): its first frame, sent in answer to the client preface, is
    a SETTINGS frame (RFC 9113 3.4). Else the reason, in a few words."""
    deadline = time.monotonic() + timeout_s
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            sock.sendall(_H2_PREFACE)
            head = b""
            while len(head) < 9:
                left = deadline - time.monotonic()
                if left <= 0:
                    return f"no answer within {timeout_s:g} s"
                sock.settimeout(left)
                chunk = sock.recv(9 - len(head))
                if not chunk:
                    return "the server closed the connection"
                head += chunk
    except TimeoutError:
        return f"no answer within {timeout_s:g} s"
    except OSError as exc:
        return str(exc)
    if head[3] != _H2_SETTINGS or int.from_bytes(head[5:9], "big") & 0x7FFFFFFF:
        return f"it answered {head[:9]!r}, not as a gRPC server"
    return None


def check_ray_address(address: str | None, timeout_s: float = RAY_CONNECT_TIMEOUT_S) -> None:
    """Fail at once, naming the address, when no Ray cluster can be reached there
    (``ray.init`` would otherwise wait about 20 s before failing, and hang on a server that
    is not Ray's).

    ``None`` and ``"local"`` start a local cluster (always fine); ``"auto"`` needs a running
    cluster on this machine (``RAY_ADDRESS`` set or ``ray start`` run); ``"ray://host:port"``
    and ``"host:port"`` must accept a TCP connection and answer the HTTP/2 preface as a gRPC
    server does, each within ``timeout_s`` (with ``RAY_USE_TLS`` set, only the connection is
    checked).

    Raises:
        UserInputError: a malformed address, or none that answers (a ``ValueError``).
    """
    if address is None or address == "local":
        return
    if not isinstance(address, str) or not address.strip():
        raise UserInputError(f"bad Ray address {address!r}; valid: 'auto', 'local', "
                             "'ray://HOST:PORT' or 'HOST:PORT'")
    if address == "auto":
        session = Path(os.environ.get("TMPDIR", "/tmp")) / "ray" / "ray_current_cluster"
        if not os.environ.get("RAY_ADDRESS") and not session.exists() and not Path(
                "/tmp/ray/ray_current_cluster").exists():
            raise UserInputError("Ray address 'auto': no running Ray cluster found on this "
                                 "machine (start one with `ray start --head`, or give "
                                 "'ray://HOST:PORT', or omit --address for a local one)")
        return
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise UserInputError(f"bad Ray address {address!r}; valid: 'auto', 'local', "
                             "'ray://HOST:PORT' or 'HOST:PORT'")
    host = host.strip("[]")  # an IPv6 literal
    if os.environ.get("RAY_USE_TLS", "0").lower() in ("1", "true"):
        try:
            with socket.create_connection((host, int(port)), timeout=timeout_s):
                return
        except OSError as exc:
            raise UserInputError(f"cannot reach a Ray cluster at {address!r}: {exc}") from None
    why = _answers_grpc(host, int(port), timeout_s)
    if why is not None:
        raise UserInputError(f"cannot reach a Ray cluster at {address!r}: {why}")


class _InitTimeout(Exception):
    """Raised in the main thread by the alarm of :func:`_bounded_ray_init`."""


def _bounded_ray_init(ray: Any, address: str | None, timeout_s: float) -> None:
    """``ray.init(address=address)``, stopped after ``timeout_s`` when an address is given and
    this is the main thread (an alarm signal, repeated each second until ``ray.init`` lets it
    through).

    Raises:
        UserInputError: no cluster answered within ``timeout_s``.
    """
    bounded = (address is not None and hasattr(signal, "setitimer")
               and threading.current_thread() is threading.main_thread())
    if not bounded:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
        return

    def ring(signum: int, frame: Any) -> None:
        raise _InitTimeout

    previous = signal.signal(signal.SIGALRM, ring)
    signal.setitimer(signal.ITIMER_REAL, timeout_s, 1.0)
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    except _InitTimeout:
        raise UserInputError(f"--address {address!r}: no Ray cluster connected within "
                             f"{timeout_s:g} s") from None
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _watch_driver(parent: Any) -> None:
    """End this Ray worker process when the campaign that sent its task dies, if that
    campaign runs on this machine (``parent``: ``{"host", "pid"}``; the process is checked
    every :data:`_WATCH_S` s by one daemon thread per worker process)."""
    if not isinstance(parent, dict) or parent.get("host") != socket.gethostname():
        return
    pid = int(parent.get("pid") or 0)
    name = f"ftfc-gym-driver-watch-{pid}"
    if pid <= 0 or any(t.name == name for t in threading.enumerate()):
        return

    def watch() -> None:
        while True:
            time.sleep(_WATCH_S)
            try:
                os.kill(pid, 0)
            except ProcessLookupError:
                os._exit(1)
            except PermissionError:  # alive, under another user: keep watching
                continue

    threading.Thread(target=watch, name=name, daemon=True).start()


def reap_local_ray(campaign_pid: int, roots: Sequence[int]) -> None:
    """The body of the helper process :func:`_start_ray_reaper` starts: every second, note
    the processes of the local Ray cluster (``roots``, Ray's node processes, and all their
    descendants, with their start times) while the campaign ``campaign_pid`` lives; once it
    is gone, SIGKILL each noted process that is still the one noted. Ray's kernel fate-sharing
    ends its node processes with the driver, but not the agents the raylet starts."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import psutil  # type: ignore[import-untyped]
    except ImportError:  # Ray ships its own copy, on the path once Ray is imported
        __import__("ray")
        import psutil
    noted: dict[int, float] = {}
    while os.getppid() == campaign_pid:
        for pid in roots:
            try:
                proc = psutil.Process(pid)
                for p in [proc, *proc.children(recursive=True)]:
                    noted[p.pid] = p.create_time()
            except psutil.Error:
                continue
        time.sleep(_WATCH_S)
    for pid, started in noted.items():
        try:
            proc = psutil.Process(pid)
            if proc.create_time() == started:
                proc.kill()
        except psutil.Error:
            continue


def _start_ray_reaper(ray: Any) -> Any:
    """A helper process that ends the local Ray cluster this process started if this process
    dies without shutting it down (:func:`reap_local_ray`); ``None`` when Ray does not say
    which processes are its node's."""
    import subprocess

    node = getattr(getattr(ray, "_private", None), "worker", None)
    node = getattr(node, "_global_node", None)
    infos = getattr(node, "all_processes", None)
    if not isinstance(infos, dict):
        return None
    roots = [int(i.process.pid) for group in infos.values() for i in group
             if getattr(getattr(i, "process", None), "pid", None)]
    code = ("import sys; from ftfc_gym.evaluation.backends import reap_local_ray; "
            f"reap_local_ray({os.getpid()}, {roots!r})")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in sys.path if p)}
    return subprocess.Popen([sys.executable, "-c", code], env=env,
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)


def _ray_execute(payload: dict[str, Any]) -> dict[str, Any]:
    _watch_driver(payload.get("parent"))
    _quiet_plant_warnings()
    return execute_payload(payload)


def _quiet_plant_warnings() -> None:
    """In a worker: no plant-version warning (the campaign's parent says it once per policy,
    :func:`~ftfc_gym.evaluation.runner.warn_plant_mismatches`, not once per worker)."""
    from ftfc_gym.controllers.rl.versions import PlantVersionWarning

    warnings.filterwarnings("ignore", category=PlantVersionWarning)


def run_ray(payloads: Sequence[dict[str, Any]], workers: int | None, address: str | None,
            on_result: ResultCallback) -> None:
    """Run the payloads as Ray tasks (one CPU each).

    Uses the Ray session already initialised in this process if there is one; otherwise
    ``ray.init(address=address)`` connects to a cluster (``address="auto"`` or
    ``"ray://host:10001"``) or, with ``address=None``, starts a local one, and shuts it down
    at the end. At most ``workers`` tasks are in flight (default: the cluster's CPU count).
    A task whose worker dies is reported as ``crashed``, one past its payload's ``timeout_s``
    is cancelled and reported as ``timeout``. Every node needs ftfc-gym installed.

    Raises:
        ImportError: Ray is not installed (``pip install 'ftfc-gym[ray]'``).
        UserInputError: no cluster at ``address`` (:func:`check_ray_address`), or none
            connected within :data:`RAY_INIT_TIMEOUT_S` (a ``ValueError``).
    """
    try:
        import ray
    except ImportError:
        raise ImportError("the Ray back end needs Ray: pip install 'ftfc-gym[ray]'") from None
    started, reaper = False, None
    if not ray.is_initialized():
        check_ray_address(address)
        _bounded_ray_init(ray, address, RAY_INIT_TIMEOUT_S)
        started = True
        if address is None:
            reaper = _start_ray_reaper(ray)
    parent = {"host": socket.gethostname(), "pid": os.getpid()}
    try:
        window = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        task = ray.remote(num_cpus=1, max_retries=0)(_ray_execute)
        queue = list(enumerate(payloads))[::-1]
        in_flight: dict[Any, tuple[int, float, float]] = {}  # ref -> (index, deadline, limit)
        try:
            while queue or in_flight:
                while queue and len(in_flight) < window:
                    i, p = queue.pop()
                    limit = float(p.get("timeout_s") or 0.0)
                    deadline = time.monotonic() + limit if limit > 0 else float("inf")
                    in_flight[task.remote({**p, "parent": parent})] = (i, deadline, limit)
                done, _ = ray.wait(list(in_flight), num_returns=1, timeout=_POLL_S)
                for ref in done:
                    i, _, _ = in_flight.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as exc:  # noqa: BLE001 - the task's worker died
                        result = {"kind": "crashed", "traceback": "",
                                  "error": f"the Ray worker died during the episode "
                                           f"({type(exc).__name__}); the other episodes "
                                           "went on"}
                    on_result(i, result)
                now = time.monotonic()
                for ref, (i, deadline, limit) in list(in_flight.items()):
                    if now > deadline:
                        ray.cancel(ref, force=True)
                        del in_flight[ref]
                        on_result(i, _timed_out(limit))
        except BaseException:
            for ref in in_flight:
                ray.cancel(ref, force=True)
            raise
    finally:
        if reaper is not None:
            reaper.kill()
            reaper.wait()
        if started:
            ray.shutdown()
