"""Sweeps (sparus_gym.training.sweeps) and the Ray evaluation backend (sparus_gym.evaluation.distributed)."""

from __future__ import annotations

import csv
import importlib.util
import json
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml

from configs import tiny_training
from sparus_gym import __version__
from sparus_gym.cli import main
from sparus_gym.evaluation.episodes import Target, evaluate
from sparus_gym.training.config import load_train_config
from sparus_gym.training.sweeps import TuneError, load_sweep

TRAIN = tiny_training()
#: One process runs this file's tests: each starts its own Ray, and two at once would share its ports.
pytestmark = pytest.mark.xdist_group("ray")


def _sweep(tmp_path, **change):
    (tmp_path / "train.yaml").write_text(yaml.safe_dump(TRAIN))
    sweep = {"train": str(tmp_path / "train.yaml"), "space": {"hyperparams.learning_rate": {"choice": [1e-4, 1e-3]}},
             "num_samples": 1, "metric": "success_rate", **change}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(sweep))
    return path


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"num_sample": 2}, "unknown key 'num_sample'"),
        ({"space": {"hyperparams.learning_rate": {"loguniform": [0.0, 1e-3]}}},
         r"space.hyperparams.learning_rate: loguniform takes \[low, high\] with 0 < low < high"),
        ({"space": {"hyperparams.learning_rate": {"uniform": [1e-3, 1e-4]}}}, "uniform takes"),
        ({"space": {"hyperparams.learning_rate": {"normal": [0, 1]}}}, "unknown distribution 'normal'"),
        ({"space": {"hyperparams.learning_rate": {"choice": []}}}, "choice takes a non-empty list"),
        ({"space": {"hyperparams.learning_rat": {"choice": [1e-4]}}}, "unknown ppo hyperparameter 'learning_rat'"),
        ({"space": {"hyperparams.n_epochs": {"randint": [1.5, 4]}}}, "randint takes"),
        ({"metric": "succes_rate"}, "metric 'succes_rate' is not a validation rate"),
        ({"scheduler": "hyperband"}, "scheduler must be one of none, asha"),
        ({"searcher": "optuna", "space": {"hyperparams.learning_rate": {"grid": [1e-4, 1e-3]}}},
         "the optuna searcher samples every value: no grid"),
        ({"seeds": [0, -1]}, "seeds must be a non-empty list of non-negative integers"),
        ({"space": {}}, "space is empty"),
    ],
)
def test_bad_search_spaces_fail_naming_the_key(tmp_path, change, message):
    with pytest.raises(TuneError, match=message) as error:
        load_sweep(_sweep(tmp_path, **change))
    assert "sweep.yaml" in str(error.value)


def test_the_shipped_sweep_loads_and_its_trials_are_training_configs():
    sweep, source = load_sweep("mixed")
    assert source == "configs/tune/mixed.yaml" and sweep.num_samples == 4
    cfg = load_train_config(sweep.train, {"total_timesteps": 1000, "hyperparams": {"clip_range": 0.3}})
    assert cfg.total_timesteps == 1000 and cfg.hyperparams["clip_range"] == 0.3
    assert cfg.hyperparams["learning_rate"] == pytest.approx(3e-4)  # the rest from the base config


ray = pytest.importorskip("ray", reason='Ray is not installed: pip install -c constraints.txt ".[ray]"')


def test_an_address_nobody_answers_at_fails_at_once_as_a_value_error():
    from sparus_gym.evaluation.distributed import ClusterError, _check_reachable

    with socket.socket() as s:  # a port just freed: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    # Ray would retry for minutes; the CLI prints a ValueError in one line.
    with pytest.raises(ClusterError, match=f"no Ray cluster at 127.0.0.1:{port}: cannot connect") as error:
        _check_reachable(f"127.0.0.1:{port}")
    assert isinstance(error.value, ValueError) and isinstance(error.value, ConnectionError)
    _check_reachable("auto")  # Ray finds those itself


@pytest.fixture(scope="module")
def local_ray():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_the_ray_backend_gives_the_local_results(local_ray, tmp_path):
    for policy in ("reactive", "straight"):
        target = Target("suite", "rocks-val")
        here = evaluate(policy, target, 3, seed=5)
        there = evaluate(policy, target, 3, seed=5, backend="ray")
        strip = [{k: v for k, v in r.row().items() if k != "decision_ms_median"} for r in here]
        assert strip == [{k: v for k, v in r.row().items() if k != "decision_ms_median"} for r in there]
    with pytest.raises(ValueError, match="workers applies to the local backend"):
        evaluate("straight", Target("suite", "rocks-val"), 1, workers=2, backend="ray")
    out = tmp_path / "out"
    assert main(["evaluate", "--policy", "straight", "--suite", "rocks-val", "--episodes", "2", "--backend", "ray",
                 "--out", str(out)]) == 0
    assert json.loads((out / "results.json").read_text())["results"][0]["episodes"] == 2


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_a_two_trial_sweep_writes_its_runs_results_and_best_config(local_ray, tmp_path):
    grid = {"hyperparams.learning_rate": {"grid": [1e-4, 1e-3]}}
    assert main(["tune", "--config", str(_sweep(tmp_path, space=grid)), "--out", str(tmp_path / "sweeps")]) == 0
    folder = tmp_path / "sweeps" / "sweep"
    with open(folder / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert sorted(float(r["hyperparams.learning_rate"]) for r in rows) == [1e-4, 1e-3]
    for r in rows:
        run = folder / "runs" / r["trial"]
        assert (run / "final_model.zip").is_file() and (run / "evaluations.csv").is_file()
        assert float(r["timesteps"]) >= 256 and r["error"] == ""
    best = yaml.safe_load((folder / "best-config.yaml").read_text())
    assert best["hyperparams"]["learning_rate"] in (1e-4, 1e-3) and best["total_timesteps"] == 256
    assert (folder / "validation.png").stat().st_size > 10_000


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_a_sweep_whose_every_trial_fails_is_an_error(local_ray, tmp_path, capsys):
    # Tune returns normally when all its trials fail: the command used to say it wrote a best config
    # it had not, and exit 0. A net layer of -1 units loads as a config and fails in every trial.
    space = {"hyperparams.policy_kwargs": {"choice": [{"net_arch": [-1]}]}}
    assert main(["tune", "--config", str(_sweep(tmp_path, space=space)), "--out", str(tmp_path / "sweeps")]) == 1
    error = capsys.readouterr().err
    assert "every trial failed (1 of 1)" in error and "results.csv" in error
    assert not (tmp_path / "sweeps" / "sweep" / "best-config.yaml").exists()


def test_the_rllib_example_trains_ppo_on_the_registered_env():
    # ray[rllib] pins its own Gymnasium: this runs in a virtualenv with it (see the README's Ray section).
    try:
        import ray.rllib.algorithms.ppo  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"RLlib is not installed beside this Gymnasium ({exc}); see the README's Ray section")
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parent.parent / "scripts" / "rllib_ppo.py"
    out = subprocess.run([sys.executable, str(script), "--iterations", "2"], capture_output=True, text=True,
                         check=True, timeout=900).stdout
    rows = [line for line in out.splitlines() if line.startswith("{'iteration'")]
    assert [r.split(",")[0] for r in rows] == ["{'iteration': 1", "{'iteration': 2"]
    assert "'env_steps': 800" in rows[1]


def _cluster_check():
    """scripts/ray_cluster_check.py, whose TwoNodeCluster starts real Ray nodes on this machine."""
    path = Path(__file__).resolve().parent.parent / "scripts" / "ray_cluster_check.py"
    spec = importlib.util.spec_from_file_location("ray_cluster_check", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def two_nodes():
    # Stopped through its own process groups, not ray stop: other Ray instances here are left alone.
    check = _cluster_check()
    root = Path(tempfile.mkdtemp(prefix="rc-", dir="/tmp"))  # pytest's tmp paths overflow Ray's socket paths
    try:
        with check.TwoNodeCluster(root) as cluster:
            yield check, cluster
        assert cluster.alive() == 0, "the cluster's processes outlived its stop"
    finally:
        shutil.rmtree(root, ignore_errors=True)


def _driver(cluster, code: str) -> str:
    """Output of ``code`` run by a driver process of the cluster (this process keeps its own Ray)."""
    out = subprocess.run([sys.executable, "-c", code], env=cluster.env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.slow  # two Ray nodes, one CPU each, and the episodes twice: about 3 min on 2 cores
def test_a_two_node_cluster_gives_the_local_episodes_on_both_nodes(two_nodes, tmp_path):
    check, cluster = two_nodes
    assert cluster.active_nodes() == 2
    command = ["evaluate", "--policy", "dwa", "--suite", "rocks-eval", "--episodes", "4"]
    check.sparus_gym([*command, "--backend", "ray", "--address", cluster.address, "--out", str(tmp_path / "ray")],
                     cluster.env, tmp_path / "ray.log")
    assert main([*command, "--out", str(tmp_path / "local")]) == 0
    there, here = check.episodes(tmp_path / "ray"), check.episodes(tmp_path / "local")
    assert len(there) == 4 and there == here  # every column but the decision times
    spread = check.tasks_by_node(cluster.address, cluster.env, ("_call",))["_call"]
    assert len(spread) == 2 and sum(spread.values()) == 4  # one episode a task, on both nodes


@pytest.mark.slow
def test_the_version_check_probes_every_node_of_the_cluster(two_nodes):
    # It used to send one probe, which landed on a single node: a node with another version went unseen.
    _, cluster = two_nodes
    versions = json.loads(_driver(cluster, "import json; "
                                           "from sparus_gym.evaluation.distributed import connect, node_versions; "
                                           f"print(json.dumps(node_versions(connect({cluster.address!r}))))"))
    assert len(versions) == 2 and set(versions.values()) == {__version__}


@pytest.mark.slow
def test_a_driver_without_the_clusters_token_fails_in_one_line(two_nodes, tmp_path):
    _, cluster = two_nodes
    wrong = tmp_path / "token"
    wrong.write_text("0" * 64)
    env = {**cluster.env, "RAY_AUTH_TOKEN_PATH": str(wrong)}
    out = subprocess.run([sys.executable, "-m", "sparus_gym", "evaluate", "--policy", "straight", "--suite",
                          "rocks-val", "--episodes", "1", "--backend", "ray", "--address", cluster.address,
                          "--out", str(tmp_path / "out")], env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 1 and "Traceback" not in out.stderr, out.stderr[-2000:]
    assert f"sparus-gym: error: cannot join the Ray cluster at {cluster.address}" in out.stderr
