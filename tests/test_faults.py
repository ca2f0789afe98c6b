"""Training under faults: an env worker that raises or dies stops the run with a checkpoint that resumes;
damaged or missing model, statistics and run-folder files are errors naming the file; a Ctrl-C while a
run starts exits with one line and leaves no run folder that cannot go on."""

from __future__ import annotations

import json
import multiprocessing as mp
import pickle
import re
import shutil
import signal
import sys
import threading
import zipfile
from functools import partial
from pathlib import Path

import faults
import gymnasium as gym
import pytest
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

from configs import tiny_training
from sparus_gym import workers
from sparus_gym.cli import main
from sparus_gym.evaluation.models import ModelError, load_policy, vecnormalize_path
from sparus_gym.training import run as training
from sparus_gym.training import sb3
from sparus_gym.training.config import load_train_config
from sparus_gym.training.run import resume, train

# Two rollouts of 16 steps per env: a fault on step 24 comes mid-rollout, after one update.
FAULT_STEP = 24
TINY = tiny_training(
    vec_env="dummy", total_timesteps=64, env_kwargs={"map": "columns"},
    hyperparams={"n_steps": 16, "batch_size": 16, "n_epochs": 1, "policy_kwargs": {"net_arch": [16]}},
    eval={"suites": ["columns-val"], "episodes": 1, "freq": 10**9},
    checkpoint_freq=10**9,  # the only checkpoint is the one a stop saves
)
STOPPED = re.compile(r"stopped at (\d+) steps: (.+); saved (\S+); continue: sparus-gym train --resume (\S+)")


def write(tmp_path: Path, data: dict, name: str = "tiny.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def train_until_the_fault(tmp_path: Path, data: dict, capsys: pytest.CaptureFixture[str]) -> tuple[str, Path]:
    """Train ``data`` through the CLI into the fault on step ``FAULT_STEP``: the cause printed and the run
    folder, after checking the checkpoint holds the steps done before it."""
    config = write(tmp_path, data)
    assert main(["train", "--config", str(config), "--out", str(tmp_path / "runs"), "--name", "run"]) == 1
    err = capsys.readouterr().err
    found = STOPPED.fullmatch(err.strip().splitlines()[-1])
    assert found, err[-2000:]
    steps, cause, checkpoint, run = int(found[1]), found[2], Path(found[3]), Path(found[4])
    # The worker's traceback comes first when it raised; the trainer shows none of its own.
    assert err.count("Traceback") == (" raised " in cause), err[-2000:]
    assert run == tmp_path / "runs" / "run"
    assert steps == (FAULT_STEP - 1) * data["n_envs"]
    assert checkpoint == run / "checkpoints" / f"rl_model_{steps}_steps.zip"
    assert checkpoint.is_file() and vecnormalize_path(checkpoint).is_file()
    assert not (run / "final_model.zip").exists()
    return cause, run


def resume_to_the_end(run: Path, cause: str, total: int) -> None:
    """``--resume`` continues from the fault's checkpoint to the end."""
    assert main(["train", "--resume", str(run)]) == 0
    first, second = json.loads((run / "summary.json").read_text())["sessions"]
    assert first["fault"] == cause and not first["interrupted"]
    assert second["fault"] is None and second["steps"] - second["new_steps"] == first["steps"]
    assert load_policy(run / "final_model.zip").model.num_timesteps >= total


@pytest.mark.parametrize(
    ("how", "cause"),
    [
        ("raise", f"env worker 2 of 2 (env 1) raised ValueError: {faults.MESSAGE}"),
        ("kill", "env worker 2 of 2 (env 1) died from signal SIGKILL"),
    ],
)
@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_a_subproc_worker_that_raises_or_dies_stops_training_with_a_checkpoint(tmp_path, monkeypatch, capsys, how,
                                                                                cause):
    monkeypatch.setattr(sb3, "_subproc_worker", partial(faults.subproc_worker, seed=1, after=FAULT_STEP, how=how))
    data = {**TINY, "vec_env": "subproc"}
    printed, run = train_until_the_fault(tmp_path, data, capsys)
    assert printed == cause
    monkeypatch.undo()
    resume_to_the_end(run, cause, data["total_timesteps"])


@pytest.mark.parametrize(
    ("how", "cause"),
    [
        ("raise", f"env worker 2 of 2 (env 2) raised ValueError: {faults.MESSAGE}"),
        ("exit", "env worker 2 of 2 (env 2) died with exit code 3"),
    ],
)
@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
def test_a_batched_worker_that_raises_or_dies_stops_training_with_a_checkpoint(tmp_path, monkeypatch, capsys, how,
                                                                                cause):
    # Three envs over two workers: the second serves env 2 alone.
    monkeypatch.setattr(sb3, "_worker", partial(faults.batched_worker, share=1, after=FAULT_STEP, how=how))
    data = {**TINY, "vec_env": "batched", "n_envs": 3, "workers": 2, "total_timesteps": 96}
    printed, run = train_until_the_fault(tmp_path, data, capsys)
    assert printed == cause
    monkeypatch.undo()
    resume_to_the_end(run, cause, data["total_timesteps"])


def test_the_in_process_batched_env_that_raises_stops_training_with_a_checkpoint(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sb3.BatchedVecEnv, "step_wait", faults.failing_step_wait(FAULT_STEP, "raise"))
    data = {**TINY, "vec_env": "batched"}
    printed, run = train_until_the_fault(tmp_path, data, capsys)
    assert printed == f"the envs in the training process raised ValueError: {faults.MESSAGE}"
    monkeypatch.undo()
    resume_to_the_end(run, printed, data["total_timesteps"])


def test_a_dead_worker_is_found_even_while_its_pipe_stays_open():
    # The worker's end of the pipe stays open here, as it does in any process the env started: no end
    # of file ever comes, and only the worker's liveness tells that it is gone.
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    process = ctx.Process(target=sys.exit, args=(4,))
    process.start()
    raised: list[sb3.EnvWorkerError] = []

    def receive() -> None:
        try:
            sb3._Pipe(parent, process, "env worker 1 of 1 (env 0)").recv()
        except sb3.EnvWorkerError as exc:
            raised.append(exc)

    thread = threading.Thread(target=receive, daemon=True)
    thread.start()
    thread.join(30)
    child.close()
    assert not thread.is_alive(), "recv waited on a dead worker"
    assert [str(e) for e in raised] == ["env worker 1 of 1 (env 0) died with exit code 4"]


def test_a_worker_that_cannot_start_is_an_error_and_leaves_no_run_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(sb3, "_worker", partial(faults.batched_worker, share=1, after=0, how="exit"))
    config = write(tmp_path, {**TINY, "vec_env": "batched", "n_envs": 3, "workers": 2})
    message = cli_error(["train", "--config", str(config), "--out", str(tmp_path / "runs"), "--name", "run"], capsys)
    assert message == "the envs did not start: env worker 2 of 2 (env 2) died with exit code 3"
    assert not (tmp_path / "runs" / "run").exists()


# -- damaged and missing files ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished run: checkpoints at 32 and 64 steps, best and final models, each with statistics."""
    tmp = tmp_path_factory.mktemp("finished")
    data = {**TINY, "checkpoint_freq": 32}
    run = tmp / "run"
    assert train(load_train_config(write(tmp, data)), run) == 0
    return run


@pytest.fixture
def run(finished, tmp_path) -> Path:
    """A copy of the finished run to damage."""
    return Path(shutil.copytree(finished, tmp_path / "run"))


@pytest.fixture
def unfinished(run) -> Path:
    """The run as if stopped at its checkpoint of 64 steps."""
    (run / "final_model.zip").unlink()
    (run / "final_model_vecnormalize.pkl").unlink()
    return run


def cli_error(args: list[str], capsys: pytest.CaptureFixture[str]) -> str:
    """The error the CLI prints for ``args``, after checking it exits 2 without a traceback."""
    code = main(args)
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err and "sparus-gym: error: " in err, err[-2000:]
    return err.split("sparus-gym: error: ", 1)[1].strip()


def evaluate_args(policy: Path, out: Path) -> list[str]:
    return ["evaluate", "--policy", str(policy), "--map", "breakwater", "--episodes", "1", "--out", str(out)]


def flip_a_byte_of(path: Path, member: str) -> None:
    """Flip a byte in the middle of ``member``'s stored data."""
    with zipfile.ZipFile(path) as z:
        info = z.getinfo(member)
    data = bytearray(path.read_bytes())
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)  # past the local header
    data[start + info.compress_size // 2] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda p: p.write_bytes(p.read_bytes()[: p.stat().st_size // 2]), "the file is truncated or corrupt"),
        (lambda p: p.write_bytes(p.read_bytes()[:-1]), "the file is truncated or corrupt"),
        (lambda p: flip_a_byte_of(p, "policy.pth"), r"(policy.pth|truncated or corrupt)"),
        (lambda p: p.write_bytes(b""), "the file is truncated or corrupt"),
    ],
    ids=["half", "last-byte-cut", "flipped-byte", "empty"],
)
def test_a_damaged_model_zip_is_an_error_naming_it(run, tmp_path, capsys, damage, message):
    model = run / "best_model.zip"
    damage(model)
    with pytest.raises(ModelError, match=rf"^{re.escape(str(model))}: not a stable-baselines3 model zip: .*{message}"):
        load_policy(model)
    assert cli_error(evaluate_args(model, tmp_path / "out"), capsys).startswith(f"{model}: not a stable-baselines3")


def test_a_zip_without_the_policy_weights_is_an_error_naming_what_is_missing(run):
    model = run / "best_model.zip"
    with zipfile.ZipFile(run / "final_model.zip") as src, zipfile.ZipFile(model, "w") as dst:
        for name in src.namelist():
            if name != "policy.pth":
                dst.writestr(name, src.read(name))
    with pytest.raises(ModelError, match=rf"{re.escape(str(model))}: .* it holds no policy.pth"):
        load_policy(model)


def test_a_damaged_checkpoint_is_an_error_and_the_one_before_it_resumes(unfinished, capsys):
    latest = unfinished / "checkpoints" / "rl_model_64_steps.zip"
    latest.write_bytes(latest.read_bytes()[:1000])
    message = cli_error(["train", "--resume", str(unfinished)], capsys)
    assert message.startswith(f"{latest}: not a stable-baselines3 model zip: the file is truncated or corrupt")
    assert message.endswith("; delete it and its statistics to resume from the checkpoint before it")
    latest.unlink()
    vecnormalize_path(latest).unlink()
    assert resume(unfinished) == 0
    sessions = json.loads((unfinished / "summary.json").read_text())["sessions"]
    assert sessions[-1]["steps"] - sessions[-1]["new_steps"] == 32


def other_statistics(path: Path) -> None:
    """Write ``VecNormalize`` statistics of a 12-sector observation to ``path``."""
    env = DummyVecEnv([lambda: gym.make("SparusMSIS-v0", observation={"sectors": 12})])
    VecNormalize(env).save(str(path))


def test_statistics_of_another_observation_are_an_error_naming_both_files(run, tmp_path, capsys):
    model, stats = run / "final_model.zip", run / "final_model_vecnormalize.pkl"
    other_statistics(stats)
    with pytest.raises(ModelError) as info:
        load_policy(model)
    shape = load_policy(model, vecnormalize=False).model.observation_space.shape
    assert str(info.value) == (f"{stats}: VecNormalize statistics of observations shaped (22,), but the model "
                               f"{model} takes {shape}: they belong to another model or env config")
    assert cli_error(evaluate_args(model, tmp_path / "out"), capsys) == str(info.value)
    with pytest.raises(ModelError, match=r"shaped \(22,\), but the model"):
        load_policy(model, vecnormalize=stats)


def test_statistics_of_another_observation_stop_a_resume(unfinished, capsys):
    stats = unfinished / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl"
    other_statistics(stats)
    assert cli_error(["train", "--resume", str(unfinished)], capsys).startswith(
        f"{stats}: VecNormalize statistics of observations shaped (22,), but the env the training config makes takes")


DAMAGED = "not VecNormalize statistics: the file is truncated or corrupt"


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda p: p.write_bytes(p.read_bytes()[:100]), DAMAGED),
        (lambda p: p.write_bytes(b"junk"), DAMAGED),
        (lambda p: p.write_bytes(pickle.dumps({"obs_rms": None})), "holds a dict, not VecNormalize statistics"),
    ],
    ids=["truncated", "junk", "another-object"],
)
def test_damaged_statistics_are_an_error_naming_them(run, tmp_path, capsys, damage, message):
    stats = run / "final_model_vecnormalize.pkl"
    damage(stats)
    with pytest.raises(ModelError, match=rf"^{re.escape(str(stats))}: {message}"):
        load_policy(run / "final_model.zip")
    assert cli_error(evaluate_args(run / "final_model.zip", tmp_path / "out"), capsys).startswith(f"{stats}: {message}")


def test_a_run_folder_missing_files_is_an_error_naming_what_is_missing(unfinished, tmp_path, capsys):
    final = unfinished / "final_model.zip"
    message = cli_error(evaluate_args(final, tmp_path / "out"), capsys)
    assert message == (f"{final}: no such model file; the run folder {unfinished} holds best_model.zip, 2 checkpoints "
                       f"in checkpoints/; the run did not finish: sparus-gym train --resume {unfinished} continues it")
    with pytest.raises(ModelError, match=rf"^{re.escape(str(unfinished))}: a folder, not a model zip; the run folder"):
        load_policy(unfinished)
    # Resuming: a checkpoint's statistics, the config, the checkpoints, the folder itself.
    (unfinished / "checkpoints" / "rl_model_vecnormalize_64_steps.pkl").unlink()
    assert cli_error(["train", "--resume", str(unfinished)], capsys) == (
        f"{unfinished}/checkpoints/rl_model_vecnormalize_64_steps.pkl: missing; the run normalises observations "
        "(normalize in its config), so checkpoint rl_model_64_steps.zip cannot go on without its statistics")
    for checkpoint in (unfinished / "checkpoints").iterdir():
        checkpoint.unlink()
    assert cli_error(["train", "--resume", str(unfinished)], capsys) == (
        f"{unfinished}: no checkpoint to resume from in {unfinished / 'checkpoints'}")
    (unfinished / "config.yaml").unlink()
    assert cli_error(["train", "--resume", str(unfinished)], capsys) == (
        f"{unfinished}: not a run folder: config.yaml, the config it trains with, is missing")
    nowhere = tmp_path / "nope"
    assert cli_error(["train", "--resume", str(nowhere)], capsys) == f"{nowhere}: no such run folder"


@pytest.mark.parametrize(
    ("file", "text", "message"),
    [
        ("summary.json", "{not json", "damaged: not a run summary"),
        ("summary.json", '{"sessions": [{"steps": 3}]}', "damaged: not a run summary"),
        ("evaluations.csv", "timesteps,success_rate\n1,x\n", "damaged: a row lacks the rates"),
        ("config.yaml", "algo: [ppo", "not valid YAML"),
    ],
)
def test_damaged_run_files_stop_a_resume_naming_them(unfinished, capsys, file, text, message):
    (unfinished / file).write_text(text)
    assert cli_error(["train", "--resume", str(unfinished)], capsys).startswith(f"{unfinished / file}: {message}")


# -- Ctrl-C while a run starts ---------------------------------------------------------------------

WORKERS = {"subproc": {"vec_env": "subproc"}, "batched": {"vec_env": "batched", "workers": 2}}
# The moment to interrupt is told from the process table, read in /proc.
needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="no /proc to find the workers in")


def train_args(config: Path, tmp_path: Path) -> list[str]:
    return ["train", "--config", str(config), "--out", str(tmp_path / "runs"), "--name", "run"]


def not_trained(run: Path, folder: str) -> str:
    return f"interrupted while starting: nothing was trained; run folder {run} {folder}"


def ctrl_c(*args: object, **kwargs: object) -> None:
    raise KeyboardInterrupt


def no_masks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Windows: no signal masks, and nothing may ask for one."""
    def unavailable(*args: object) -> None:
        raise AssertionError("pthread_sigmask called without signal masks")

    monkeypatch.setattr(workers, "_MASKS", False)
    monkeypatch.setattr(signal, "pthread_sigmask", unavailable)
    monkeypatch.setattr(workers.resource_tracker, "ensure_running", unavailable)


@pytest.mark.parametrize("masks", [True, False], ids=["posix", "no-masks"])
def test_a_ctrl_c_while_workers_are_started_is_held_until_they_all_are(monkeypatch, masks):
    if not masks:
        no_masks(monkeypatch)
    # A background shell may have started the tests with SIGINT ignored; a terminal's Ctrl-C would not be.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        went_on = False
        with pytest.raises(KeyboardInterrupt), workers.starting_workers("spawn"):
            signal.raise_signal(signal.SIGINT)
            went_on = True
        assert went_on
    finally:
        signal.signal(signal.SIGINT, previous)


def test_a_worker_ignores_ctrl_c_without_signal_masks(monkeypatch):
    no_masks(monkeypatch)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        workers.ignore_ctrl_c()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        signal.raise_signal(signal.SIGINT)  # ignored: no KeyboardInterrupt
    finally:
        signal.signal(signal.SIGINT, previous)


@needs_proc
@pytest.mark.parametrize("vec_env", ["subproc", "batched"])
def test_ctrl_c_while_the_workers_start_exits_with_one_line_and_no_run_folder(tmp_path, vec_env):
    config = write(tmp_path, {**TINY, **WORKERS[vec_env], "total_timesteps": 256})
    run = tmp_path / "runs" / "run"
    # The two workers exist, and for seconds yet import numpy, torch and numba: the Ctrl-C reaches
    # them there, and the main process waiting for their first answer.
    code, out = faults.interrupt(train_args(config, tmp_path), lambda pid: len(faults.workers_of(pid)) == 2)
    assert code == 130, out
    assert out.splitlines() == [f"training ppo into {run}", not_trained(run, "not created")]
    assert not run.exists()


@pytest.mark.slow  # over 20 s on 2 cores: the CI's slow tier runs it
@needs_proc
@pytest.mark.parametrize("vec_env", ["subproc", "batched"])
def test_ctrl_c_as_learning_starts_leaves_no_folder_that_cannot_go_on(tmp_path, vec_env):
    config = write(tmp_path, {**TINY, **WORKERS[vec_env], "total_timesteps": 512})
    run = tmp_path / "runs" / "run"
    # config.yaml is written once the workers have answered and the model is built: learning is next.
    code, out = faults.interrupt(train_args(config, tmp_path), lambda pid: (run / "config.yaml").is_file())
    assert code == 130 and "Traceback" not in out and len(out.splitlines()) <= 3, out
    if run.exists():  # the Ctrl-C came after the first steps (a loaded machine): they are saved
        resume = re.escape(f"continue: sparus-gym train --resume {run}")
        assert re.search(rf"^interrupted at \d+ steps; saved \S+; {resume}$", out, re.MULTILINE), out
        assert main(["train", "--resume", str(run)]) == 0
    else:
        assert out.splitlines()[-1] == not_trained(run, "removed")
        assert main(train_args(config, tmp_path)) == 0  # the same command starts the run again
    assert load_policy(run / "final_model.zip").model.num_timesteps >= 512


def test_ctrl_c_while_the_model_is_built_stops_the_workers_and_makes_no_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(PPO, "_setup_model", ctrl_c)
    run = tmp_path / "run"
    assert train(load_train_config(write(tmp_path, {**TINY, "vec_env": "subproc"})), run) == 130
    assert capsys.readouterr().out.splitlines() == [not_trained(run, "not created")]
    assert not run.exists()
    assert mp.active_children() == []


class CtrlCAsLearningStarts(BaseCallback):
    """Acts as a Ctrl-C once the run folder is written, before the first step."""

    def _on_training_start(self) -> None:
        raise KeyboardInterrupt

    def _on_step(self) -> bool:
        return True


def test_a_folder_written_before_the_ctrl_c_is_removed_and_the_same_name_starts_again(tmp_path, capsys):
    config = write(tmp_path, TINY)
    run = tmp_path / "runs" / "run"
    assert train(load_train_config(config), run, extra_callbacks=[CtrlCAsLearningStarts()]) == 130
    assert capsys.readouterr().out.splitlines() == [not_trained(run, "removed")]
    assert not run.exists()
    assert main(train_args(config, tmp_path)) == 0
    assert (run / "final_model.zip").is_file()


def test_a_resume_interrupted_while_it_starts_leaves_the_run_to_resume(unfinished, monkeypatch, capsys):
    files = {p: p.read_bytes() for p in unfinished.rglob("*") if p.is_file() and p.name != "command.txt"}
    monkeypatch.setattr(training, "load_model", ctrl_c)
    assert main(["train", "--resume", str(unfinished)]) == 130
    assert capsys.readouterr().out.splitlines() == [
        not_trained(unfinished, f"keeps its checkpoints; continue: sparus-gym train --resume {unfinished}")]
    assert {p: p.read_bytes() for p in files} == files
    monkeypatch.undo()
    assert main(["train", "--resume", str(unfinished)]) == 0


@needs_proc
def test_ctrl_c_while_evaluate_starts_its_workers_exits_with_one_line(tmp_path):
    # The pool's workers, still importing when the Ctrl-C reaches the whole group, print nothing of their own.
    args = ["evaluate", "--policy", "dwa", "--suite", "rocks-eval", "--episodes", "4", "--workers", "2",
            "--out", str(tmp_path / "out")]
    code, out = faults.interrupt(args, lambda pid: len(faults.workers_of(pid)) == 2)
    lines = [line for line in out.replace("\r", "\n").splitlines() if line.strip() and "episode" not in line]
    assert code == 130 and lines == ["sparus-gym: interrupted"], out
    assert not (tmp_path / "out" / "results.json").exists()


def test_an_interrupt_python_swallowed_is_raised_again_at_the_next_step():
    # A signal whose KeyboardInterrupt lands in an import-lock or weakref callback is only printed as
    # "Exception ignored": the run would go on to its end. The run's callback raises it again.
    from sparus_gym.training import run as training_run

    watch = training_run._signal_watch()
    training_run._SIGNALLED.clear()
    assert watch._on_step()
    training_run._SIGNALLED.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            watch._on_step()
    finally:
        training_run._SIGNALLED.clear()
