"""Refusals at the edges: render modes of another type, a Ray address without Ray or that is
no Ray cluster, controller configuration fields of the wrong type or size, one model named
twice, a model that ignores the FDI report offered, and Ray workers outliving their
campaign."""

from __future__ import annotations

import http.server
import os
import socket
import subprocess
import sys
import textwrap
import threading
import time

import gymnasium as gym
import pytest

import ftfc_gym.envs  # noqa: F401  registers the IDs
from ftfc_gym.cli.main import main
from ftfc_gym.controllers.agents import agent_path, shipped_contract
from ftfc_gym.controllers.registry import make_policy
from ftfc_gym.controllers.rl.policy import CheckpointError
from ftfc_gym.errors import UserInputError
from ftfc_gym.evaluation import backends
from ftfc_gym.evaluation.checks import check_backend, check_policy_fits, check_same_files

RATE = "ftfc_gym/B747-RateTracking-v1"


@pytest.mark.parametrize("mode", [5, 2.0, ["human"], b"human", True])
def test_a_render_mode_that_is_no_string_is_named(mode):
    """Regression: ``render_mode=5`` ended in an ``AttributeError`` inside ``gym.make``."""
    with pytest.raises(ValueError, match=r"render_mode must be one of \['rgb_array', 'human'\]"):
        gym.make(RATE, render_mode=mode)


def test_an_address_without_the_ray_backend_is_refused(capsys, no_flying):
    """Regression: ``--address`` without ``--backend ray`` was accepted without a word."""
    with pytest.raises(UserInputError, match="--address 'ray://h:1'.*--backend ray"):
        check_backend("local", "ray://h:1")
    code = main(["evaluate", "--policy", "zero", "--address", "ray://h:1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "--address" in err[0] and "--backend ray" in err[0]


@pytest.fixture()
def silent_server():
    """A local TCP socket that accepts connections and never says anything."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen()
    yield f"127.0.0.1:{sock.getsockname()[1]}"
    sock.close()


@pytest.fixture()
def http_server():
    """A local HTTP/1.1 server."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                             http.server.BaseHTTPRequestHandler)
    server.RequestHandlerClass.log_message = lambda *a: None
    threading.Thread(target=server.serve_forever, daemon=True).start()
    yield f"127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


@pytest.fixture()
def http2_server():
    """A local server that answers as an HTTP/2 (gRPC) server does: a SETTINGS frame."""
    sock = socket.socket()
    sock.bind(("127.0.0.1", 0))
    sock.listen()

    def serve() -> None:
        while True:
            try:
                conn, _ = sock.accept()
            except OSError:
                return
            conn.sendall(bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))
            conn.close()

    threading.Thread(target=serve, daemon=True).start()
    yield f"127.0.0.1:{sock.getsockname()[1]}"
    sock.close()


@pytest.mark.parametrize("prefix", ["", "ray://"])
def test_a_ray_address_that_is_no_ray_cluster_is_refused(prefix, silent_server, http_server,
                                                         http2_server, capsys, no_flying):
    """Regression: a socket that accepts and says nothing, or an HTTP server, passed the TCP
    check, and ``ray.init`` then hung for over 120 s. The address must answer the HTTP/2
    preface as Ray's gRPC servers do, within the connect timeout."""
    with pytest.raises(UserInputError, match=f"no answer within "
                                             f"{backends.RAY_CONNECT_TIMEOUT_S:g} s"):
        backends.check_ray_address(prefix + silent_server)
    with pytest.raises(UserInputError, match="not as a gRPC server"):
        backends.check_ray_address(prefix + http_server)
    backends.check_ray_address(prefix + http2_server)
    code = main(["evaluate", "--policy", "zero", "--backend", "ray", "--address",
                 prefix + http_server])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and http_server in err[0], err


def test_ray_init_is_bounded():
    """``ray.init`` on an address that answers and then never connects is stopped after the
    bound, as a one-line user error."""

    class Hanging:
        def init(self, **kwargs):
            time.sleep(30)

    with pytest.raises(UserInputError, match="no Ray cluster connected within 0.2 s"):
        backends._bounded_ray_init(Hanging(), "ray://127.0.0.1:1", 0.2)


def test_a_ray_worker_ends_with_its_campaign():
    """A Ray worker process running a task of a campaign on its machine ends when that
    campaign's process is gone (the worker watch of ``_ray_execute``)."""
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    code = ("import socket, time\n"
            "from ftfc_gym.evaluation.backends import _watch_driver\n"
            f"_watch_driver({{'host': socket.gethostname(), 'pid': {gone.pid}}})\n"
            "time.sleep(30)\n")
    worker = subprocess.Popen([sys.executable, "-c", code],
                              env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)})
    assert worker.wait(timeout=25) == 1


@pytest.mark.parametrize(("name", "config", "words"), [
    ("ndi-mpc", {"horizon": 10**6}, ["horizon", "100"]),
    ("ndi-mpc", {"max_iter": 10**12}, ["max_iter", "100000"]),
    ("ndi-mpc", {"q_weight": "x"}, ["NdiMpcConfig.q_weight", "'x'"]),
    ("ndi-mpc", {"sample_time": "x"}, ["NdiMpcConfig.sample_time", "real number"]),
    ("ndi-mpc", {"use_fdi": "x"}, ["NdiMpcConfig.use_fdi", "True or False"]),
    ("ndi-mpc", {"qu_weight": [1e-4] * 10**5}, ["NdiMpcConfig.qu_weight", "256"]),
    ("ndi-pinv", {"weights": "x"}, ["NdiPinvConfig.weights"]),
    ("ndi-pinv", {"integral_gain": "x"}, ["NdiPinvConfig.integral_gain"]),
    ("indi", {"error_time_constants": "x"}, ["IndiConfig.error_time_constants", "None"]),
    ("indi", {"accel_limit": [[1, 2], "x"]}, ["IndiConfig.accel_limit"]),
    ("conventional", {"damping": "x"}, ["ConventionalConfig.damping"]),
    ("conventional", {"weight_lb": "x"}, ["ConventionalConfig.weight_lb", "or None"]),
])
def test_a_config_field_of_the_wrong_type_or_size_is_named(name, config, words):
    """Regression: ``{'horizon': 10**6}`` was accepted and asked for 107 MiB at the first
    solve; ``{'q_weight': 'x'}`` failed as NumPy's "could not convert string to float"."""
    env = gym.make(RATE, duration_s=1.0)
    with pytest.raises(ValueError) as err:
        make_policy(name, env, config)
    for w in words:
        assert w in str(err.value), (w, str(err.value))
    env.close()


def test_a_config_in_bounds_is_taken():
    env = gym.make(RATE, duration_s=1.0)
    policy = make_policy("ndi-mpc", env, {"horizon": 100, "q_weight": [[1, 0, 0], [0, 1, 0],
                                                                       [0, 0, 1]]})
    assert policy is not None
    env.close()


def test_a_shipped_agent_and_its_file_are_one_model(tmp_path):
    """The same model named as a shipped agent and as a checkpoint of its file is refused as
    one model given twice (paths are compared resolved, through a symbolic link too)."""
    link = tmp_path / "link.zip"
    link.symlink_to(agent_path("ppo-rate"))
    with pytest.raises(UserInputError, match="same checkpoint"):
        check_same_files(["ppo-rate", f"ppo:{link}"])
    with pytest.raises(UserInputError, match="same checkpoint"):
        check_same_files([f"ppo:{link}", f"ppo:{agent_path('ppo-rate')}"])


@pytest.mark.slow
def test_a_model_that_ignores_an_offered_fdi_report_is_said(capsys):
    """Regression: a no-FDI agent flown on a scenario that offers FDI was accepted without a
    word."""
    spec = f"ppo:{agent_path('ppo-rate-nofdi')}"
    capsys.readouterr()
    contract = shipped_contract("ppo-rate-nofdi")  # the agent's action set and observation
    assert check_policy_fits(spec, RATE, "nominal", {"duration_s": 1.0, **contract}) is False
    lines = [ln for ln in capsys.readouterr().err.splitlines() if "FDI report" in ln]
    assert len(lines) == 1 and spec in lines[0] and "nominal" in lines[0], lines
    assert check_policy_fits(spec, RATE, "nominal", {"duration_s": 1.0, "fdi_mode": "none",
                                                     **contract}) is False
    assert not [ln for ln in capsys.readouterr().err.splitlines() if "FDI report" in ln]


@pytest.mark.parametrize("agent", ["ppo-rate", "sac-rate-nominal"])
def test_an_agent_names_what_its_observation_lacks(agent):
    """Regression: a shipped agent's ``predict`` raised a bare ``IndexError`` on a short
    ``state`` or a flat array, and a ``KeyError`` on a missing key."""
    env = gym.make(RATE, duration_s=1.0, **shipped_contract(agent))
    obs, _ = env.reset(seed=0)
    policy = make_policy(agent, env)
    with pytest.raises(ValueError, match="'state' has shape \\(5,\\)"):
        policy.predict({**obs, "state": obs["state"][:5]})
    with pytest.raises(ValueError, match="no 'state' key"):
        policy.predict({k: v for k, v in obs.items() if k != "state"})
    with pytest.raises(TypeError, match="dict observation"):
        policy.predict(obs["state"])
    policy.predict(obs)
    env.close()


def test_a_controller_names_a_missing_state_key():
    env = gym.make(RATE, duration_s=1.0)
    obs, _ = env.reset(seed=0)
    with pytest.raises(ValueError, match="no 'state' key"):
        make_policy("zero", env).predict({k: v for k, v in obs.items() if k != "state"})
    env.close()


@pytest.mark.parametrize(("kwargs", "word"), [
    ({"nokey": 1}, "nokey"), ({"plant_dt": 0}, "plant_dt"), ({"duration_s": "x"}, "duration_s")])
def test_the_python_api_refuses_env_keywords_before_flying(kwargs, word, no_flying_runner):
    """Regression: ``ftfc_gym.evaluate(..., env_kwargs={'nokey': 1})`` and ``{'plant_dt': 0}``
    were flown before they were refused (an ``EvaluationFailed`` per episode)."""
    import ftfc_gym

    with pytest.raises(UserInputError, match=word):
        ftfc_gym.evaluate("zero", env_kwargs=kwargs, progress=False)
    with pytest.raises(UserInputError, match="--address"):
        ftfc_gym.evaluate("zero", address="ray://h:1", progress=False)


@pytest.fixture()
def no_flying_runner(monkeypatch):
    """Fail the test if the runner dispatches any episode."""
    from ftfc_gym.evaluation import runner

    def refuse(*args, **kwargs):
        raise AssertionError("an episode was started before the check")

    for name in ("run_inline", "run_local", "run_ray"):
        monkeypatch.setattr(runner, name, refuse)


def test_a_local_ray_cluster_ends_with_its_campaign(tmp_path):
    """Regression: SIGKILL to a campaign on a local Ray cluster ended the task's worker and
    Ray's node processes, but the agents the raylet starts lived on. The reaper helper notes
    the node's processes and their descendants and kills them once the campaign is gone
    (here a stand-in node with a child, no Ray needed)."""
    import psutil  # the ray extra installs it; the reaper needs it
    pids = tmp_path / "pids"
    campaign = textwrap.dedent(f"""
        import subprocess, sys, time, os
        node = subprocess.Popen([sys.executable, "-c",
            "import subprocess, sys, time; "
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(300)']); "
            "open({str(pids)!r}, 'w').write(str(c.pid)); time.sleep(300)"])
        while not os.path.exists({str(pids)!r}) or not open({str(pids)!r}).read():
            time.sleep(0.05)
        code = ("from ftfc_gym.evaluation.backends import reap_local_ray; "
                f"reap_local_ray({{os.getpid()}}, [{{node.pid}}])")
        subprocess.Popen([sys.executable, "-c", code])
        print(node.pid, flush=True)
        time.sleep(300)
    """)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    proc = subprocess.Popen([sys.executable, "-c", campaign], stdout=subprocess.PIPE, text=True,
                            env=env)
    node = int(proc.stdout.readline())
    child = int(pids.read_text())
    time.sleep(2.5)  # the reaper notes the processes every second
    proc.kill()
    proc.wait()
    gone, alive = psutil.wait_procs([psutil.Process(node), psutil.Process(child)], timeout=20)
    assert not alive, f"left behind: {alive}"


def test_a_model_on_the_sensor_observation_is_told_about_privileged():
    """A model trained with the truth channels (``privileged=True``), bound to the default
    (sensor) observation: the refusal names the channels and the keyword that adds them."""
    from ftfc_gym.envs.layout import observation_layout
    from ftfc_gym.envs.scaling import ObservationActionTransform

    trained = ObservationActionTransform.from_layout(observation_layout("rate", privileged=True))
    with pytest.raises(ValueError, match=r"thrust_1.*privileged=True"):
        trained.bind(observation_layout("rate"))
    trained.bind(observation_layout("rate", privileged=True))


def test_a_model_flown_at_another_control_step_than_trained_is_refused(tmp_path):
    """Regression: a model trained at 0.1 s flew a default 0.02-s env with nothing said, its
    per-step increments then five times as fast as trained."""
    import json
    import shutil
    import zipfile

    from ftfc_gym.controllers.rl.policy import MODEL_MEMBER
    from ftfc_gym.training.model_files import compact_model_zip

    path = tmp_path / "model.zip"
    shutil.copy(agent_path("ppo-rate"), path)
    with zipfile.ZipFile(path) as archive:
        member = json.loads(archive.read(MODEL_MEMBER))
    member["training"]["env_kwargs"]["control_dt"] = 0.1
    compact_model_zip(path, {MODEL_MEMBER: json.dumps(member).encode()})
    contract = shipped_contract("ppo-rate")
    env = gym.make(RATE, duration_s=1.0, **contract)
    try:
        with pytest.raises(CheckpointError, match=r"control step of 0\.1 s.*0\.02 s.*"
                                                  r"control_dt=0\.1"):
            make_policy(f"ppo:{path}", env)
    finally:
        env.close()
    env = gym.make(RATE, duration_s=1.0, control_dt=0.1, **contract)
    try:
        obs, _ = env.reset(seed=0)
        make_policy(f"ppo:{path}", env).predict(obs)
    finally:
        env.close()
