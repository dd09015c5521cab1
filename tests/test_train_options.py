"""``regret-search train``: every option checked before any work, extras said in one line,
the progress bar on, ``--timesteps`` rounding said, ``--out`` not overwritten silently."""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from regret_search_env.agents.learned import LearnedAgent, read_metadata
from regret_search_env.cli import cli_entry

ROOT = Path(__file__).resolve().parents[1]
SMALL_PPO = {"n_steps": 32, "batch_size": 64, "n_epochs": 1}
CPUS = len(os.sched_getaffinity(0))


def _error(capsys, argv) -> str:
    """The one ``regret-search: error:`` line that ``argv`` ends with (exit status 2).

    Integer flags are checked twice: their lower bound by the parser (which exits), the
    rest by the trainer's own checks (which ``cli_entry`` reports); both end in one line.
    """
    try:
        status = cli_entry(argv)
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("regret-search: error: "), captured.err
    return lines[0].removeprefix("regret-search: error: ")


def _range(name: str, value: str, allowed: str) -> str:
    return f"{name} = {value} is out of range: expected {allowed}"


INT = "an integer in"


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--num-cpus", "-1"], "argument --num-cpus: -1 is out of range: expected an integer >= 0"),
        (
            ["--num-cpus", "999"],
            _range("num_cpus (--num-cpus)", "999", f"{INT} [0, {min(CPUS, 8)}]"),
        ),
        (["--n-envs", "0"], "argument --n-envs: 0 is out of range: expected an integer >= 1"),
        (["--n-envs", "2000"], _range("n_envs (--n-envs)", "2000", f"{INT} [1, 1024]")),
        (["--timesteps", "0"], "argument --timesteps: 0 is out of range: expected an integer >= 1"),
        (["--checkpoint-freq", "-1"], "argument --checkpoint-freq: -1 is out of range"),
        (["--seed", "-1"], "argument --seed: -1 is out of range: expected an integer >= 0"),
        (["--scenario", "x"], _range("scenario (--scenario)", "'x'", "one of 'high_accuracy_")),
        (["--ordering", "x"], _range("ordering (--ordering)", "'x'", "one of 'paper'")),
        (["--regret-preset", "x"], _range("regret_preset (--regret-preset)", "'x'", "one of")),
        (
            ["--num-env-runners", "2"],
            _range("--num-env-runners", "2", "not given with --backend sb3"),
        ),
        (["--backend", "rllib", "--algo", "dqn"], _range("--algo", "'dqn'", "ppo (the rllib")),
        (["--backend", "rllib", "--n-envs", "4"], _range("--n-envs", "4", "not given with")),
        (["--backend", "rllib", "--no-progress"], _range("--no-progress", "True", "not given")),
        (["--credit", "x"], "argument --credit: invalid choice: 'x' (choose from 'team', 'own')"),
        (
            ["--workload-weight", "-1"],
            _range("workload_weight (--workload-weight)", "-1.0", "a finite real number in [0,"),
        ),
        (["--workload-weight", "nan"], "workload_weight (--workload-weight) = nan is out of"),
        (["--workload-weight", "x"], "argument --workload-weight: invalid float value: 'x'"),
        (
            ["--backend", "rllib", "--workload-weight", "inf"],
            "workload_weight (--workload-weight) = inf is out of range",
        ),
        (["--hyper", "nonsense=1"], _range("hyper", "['nonsense']", "keyword arguments of PPO")),
        (["--hyper", "gamma"], "argument --hyper: 'gamma': expected KEY=VALUE"),
        (["--hyper", "gamma=0.9", "--hyper", "gamma=0.99"], _range("--hyper", "'gamma'", "each")),
        (["--backend", "rllib", "--hyper", "gamma=0.9"], "not given with --backend rllib"),
    ],
)
def test_bad_train_options_are_refused_before_any_work(capsys, tmp_path, flags, message):
    out = tmp_path / "out"
    assert message in _error(capsys, ["train", *flags, "--out", str(out)])
    assert not out.exists()


@pytest.mark.slow
def test_bad_rllib_options_are_refused_before_ray_starts(capsys, tmp_path):
    pytest.importorskip("ray.rllib")
    out = tmp_path / "out"
    rllib = ["train", "--backend", "rllib", "--out", str(out)]
    cases = [
        (["--num-env-runners", "-1"], "argument --num-env-runners: -1 is out of range"),
        (["--num-env-runners", str(CPUS + 1)], f"expected an integer in [0, {CPUS}]"),
        (["--checkpoint-every", "-1"], "argument --checkpoint-every: -1 is out of range"),
        (["--timesteps", "0"], "argument --timesteps: 0 is out of range"),
        (["--ray-address", ""], "ray_address (--ray-address) = ''"),
    ]
    for flags, message in cases:
        assert message in _error(capsys, [*rllib, *flags])
    assert not out.exists()
    from regret_search_env.training.rllib import train_rllib

    for kw, message in [
        ({"gamma": 0.0}, _range("gamma", "0.0", "a finite real number in (0, 1]")),
        ({"lr": float("nan")}, "lr = nan"),
        ({"minibatch_size": 5000}, _range("minibatch_size", "5000", f"{INT} [1, 2000]")),
        ({"num_cpus": 0}, "num_cpus = 0"),
    ]:
        with pytest.raises(ValueError, match=re.escape(message)):
            train_rllib(out=out, log=None, **kw)
    assert not out.exists()


def test_train_refuses_an_out_that_is_a_file_or_holds_a_policy(capsys, tmp_path):
    file = tmp_path / "file"
    file.write_text("x")
    assert "out (--out) = " in _error(capsys, ["train", "--out", str(file)])
    policy = tmp_path / "policy"
    policy.mkdir()
    (policy / "metadata.json").write_text("{}")
    message = _error(capsys, ["train", "--out", str(policy)])
    assert "it holds metadata.json; pass --overwrite" in message
    assert (policy / "metadata.json").read_text() == "{}"


def _cli(argv, prelude=""):
    entry = "from regret_search_env.cli import cli_entry"
    code = f"{prelude}\n{entry}\nraise SystemExit(cli_entry({argv!r}))"
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    return subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=600
    )


@pytest.mark.parametrize(
    ("missing", "argv", "extra"),
    [
        ("stable_baselines3", [], "pip install 'regret-search-env[rl]'"),
        ("supersuit", [], "pip install 'regret-search-env[rl]'"),
        ("torch", [], "pip install 'regret-search-env[rl]'"),
        ("ray", ["--backend", "rllib"], "pip install 'regret-search-env[rl,ray]'"),
    ],
)
def test_a_missing_extra_is_one_line_naming_it(tmp_path, missing, argv, extra):
    out = tmp_path / "out"
    proc = _cli(["train", *argv, "--out", str(out)], f"import sys; sys.modules[{missing!r}] = None")
    assert proc.returncode == 2 and proc.stdout == ""
    what = "--backend rllib" if argv else "(Stable-Baselines3)"
    assert proc.stderr.strip().splitlines() == [
        f"regret-search: error: regret-search train {what} "
        f"needs {missing}, which is not installed: {extra}"
    ]
    assert not out.exists()


@pytest.mark.slow
def test_train_with_the_progress_bar_as_documented(tmp_path):
    """No ``--no-progress``: the bar counts to the rounded number of robot-steps.

    Without tqdm (not installed with the library, only with its ``rl`` extra) the same
    command says so in one line before any work.
    """
    out = tmp_path / "ppo"
    argv = ["train", "--scenario", "low_accuracy_high_cost", "--station", "ev"]
    argv += ["--timesteps", "2000", "--n-envs", "1", "--checkpoint-freq", "0", "--out", str(out)]
    proc = _cli(argv)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert "Warning" not in proc.stderr + proc.stdout
    if importlib.util.find_spec("tqdm") is None:
        assert proc.returncode == 2 and not out.exists()
        assert proc.stderr.strip().splitlines() == [
            "regret-search: error: the progress bar (pass --no-progress to go without) needs "
            "tqdm, which is not installed: pip install 'regret-search-env[rl]'"
        ]
        return
    assert proc.returncode == 0, proc.stderr
    text = " ".join((proc.stdout + proc.stderr).split())  # the console wraps long lines
    assert (
        "training 2,560 robot-steps: --timesteps 2,000 rounded up to whole PPO rollouts of "
        "256 steps x 10 robot slots = 2,560 robot-steps"
    ) in text
    assert "2,560/2,560" in text
    assert read_metadata(out)["timesteps"] == 2_560
    LearnedAgent.load(out)


@pytest.mark.slow
def test_rounding_up_timesteps_trains_exactly_what_the_rounded_number_trains(tmp_path):
    from regret_search_env.training.sb3 import planned_timesteps, train

    notes = []
    kw = dict(n_envs=1, checkpoint_freq=0, progress_bar=False, hyper=SMALL_PPO)
    assert planned_timesteps("ppo", 700, 10, SMALL_PPO) == 960
    train("ppo", "high_accuracy_low_cost", "ev", 700, 3, tmp_path / "a", log=notes.append, **kw)
    train("ppo", "high_accuracy_low_cost", "ev", 960, 3, tmp_path / "b", log=notes.append, **kw)
    assert notes == [
        "training 960 robot-steps: --timesteps 700 rounded up to whole PPO rollouts of 32 "
        "steps x 10 robot slots = 320 robot-steps"
    ]
    a, b = (np.load(tmp_path / d / "policy.npz") for d in "ab")
    assert a.files == b.files and all((a[k] == b[k]).all() for k in a.files)
    assert read_metadata(tmp_path / "a")["timesteps"] == read_metadata(tmp_path / "b")["timesteps"]
    assert read_metadata(tmp_path / "a")["timesteps_requested"] == 700


@pytest.mark.slow
def test_overwrite_replaces_what_the_earlier_run_wrote(tmp_path):
    from regret_search_env.training.sb3 import train

    out = tmp_path / "ppo"
    kw = dict(n_envs=1, progress_bar=False, hyper=SMALL_PPO)
    train("ppo", "high_accuracy_low_cost", "ev", 500, 0, out, checkpoint_freq=100, **kw)
    assert list((out / "checkpoints").iterdir())
    (out / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match=r"out \(--out\) = .*pass --overwrite"):
        train("ppo", "high_accuracy_low_cost", "ev", 500, 0, out, checkpoint_freq=0, **kw)
    train(
        "ppo", "high_accuracy_low_cost", "ev", 500, 1, out, checkpoint_freq=0, overwrite=True, **kw
    )
    assert not (out / "checkpoints").exists() and (out / "notes.txt").read_text() == "mine"
    assert read_metadata(out)["seed"] == 1


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"credit": "mission"}, "credit (--credit) = 'mission' is out of range: expected one of"),
        ({"workload_weight": -0.5}, "workload_weight (--workload-weight) = -0.5 is out of range"),
        ({"workload_weight": "1"}, "workload_weight (--workload-weight) = '1'"),
        ({"workload_weight": True}, "workload_weight (--workload-weight) = True"),
    ],
)
def test_training_signal_options_are_checked_by_name(tmp_path, kw, message):
    pytest.importorskip("stable_baselines3")
    from regret_search_env.training.sb3 import train

    with pytest.raises(ValueError, match=re.escape(message)):
        train(out=tmp_path / "out", progress_bar=False, **kw)
    assert not (tmp_path / "out").exists()


def test_reward_flag_is_a_deprecated_alias_of_credit(capsys, tmp_path):
    """``--reward`` warns (one line) and means ``--credit``; against ``--credit`` it is refused."""
    out = tmp_path / "out"
    message = _error(capsys, ["train", "--reward", "own", "--credit", "team", "--out", str(out)])
    assert (
        message
        == "--reward = 'own' is out of range: expected the same as --credit team (its old name)"
    )
    from regret_search_env.cli.train import resolve_credit_flag, train_defaults

    args = train_defaults(out)
    args.update(reward="own")
    ns = argparse.Namespace(**args)
    resolve_credit_flag(ns)
    assert (ns.credit, ns.reward) == ("own", None)
    assert capsys.readouterr().err.strip().splitlines() == [
        "regret-search: warning: --reward team|own is deprecated and removed in the next "
        "release: use --credit own (whose reward each robot learns from)"
    ]
    ns = argparse.Namespace(**train_defaults(out))
    resolve_credit_flag(ns)
    assert (ns.credit, ns.reward) == ("team", None) and capsys.readouterr().err == ""


def test_reward_flag_says_what_is_learned(capsys, tmp_path):
    """``--reward mission|tradeoff`` against ``--workload-weight``: each mismatch refused."""
    out = tmp_path / "out"
    message = _error(capsys, ["train", "--reward", "tradeoff", "--out", str(out)])
    assert message == (
        "--workload-weight = 'missing' is out of range: expected a real number >= 0 with "
        "--reward tradeoff (LAMBDA)"
    )
    argv = ["train", "--reward", "mission", "--workload-weight", "0.5", "--out", str(out)]
    assert _error(capsys, argv).startswith("--workload-weight = 0.5 is out of range: expected none")
    from regret_search_env.cli.train import resolve_credit_flag, train_defaults

    for reward, weight in (("tradeoff", 0.5), ("mission", None), (None, 0.5)):
        args = train_defaults(out)
        args.update(reward=reward, workload_weight=weight)
        ns = argparse.Namespace(**args)
        resolve_credit_flag(ns)
        assert (ns.credit, ns.reward, ns.workload_weight) == ("team", None, weight)
    assert capsys.readouterr().err == ""
    assert not out.exists()


@pytest.mark.slow
def test_deprecated_reward_argument_of_train_warns_and_trains_that_credit(tmp_path):
    from regret_search_env.training.sb3 import train

    kw = dict(n_envs=1, checkpoint_freq=0, progress_bar=False, hyper=SMALL_PPO)
    with pytest.warns(FutureWarning, match="reward= of the trainers is deprecated"):
        train("ppo", "low_accuracy_high_cost", "ev", 320, 0, tmp_path / "p", reward="own", **kw)
    meta = read_metadata(tmp_path / "p")
    assert meta["credit"] == meta["reward"] == "own" and meta["workload_weight"] is None
    assert meta["training_signal"] == "mission cost"


@pytest.mark.slow
def test_train_on_the_tradeoff_writes_a_loadable_policy(tmp_path):
    """``--workload-weight 0.5``: a tiny SB3 run; the policy loads and plays an episode."""
    from regret_search_env.agents import make_team

    out = tmp_path / "tradeoff"
    argv = ["train", "--timesteps", "2560", "--n-envs", "1", "--workload-weight", "0.5"]
    argv += ["--credit", "own", "--checkpoint-freq", "0", "--no-progress", "--out", str(out)]
    proc = _cli(argv)
    assert proc.returncode == 0, proc.stderr
    assert "Warning" not in proc.stderr + proc.stdout
    text = " ".join(proc.stdout.split())
    assert "ppo trained for 2,560 robot-steps on the found - 0.5 * services (credit own)" in text
    meta = read_metadata(out)
    assert meta["credit"] == "own" and meta["workload_weight"] == 0.5
    assert meta["training_signal"] == "found - 0.5 * services"
    assert "--workload-weight 0.5" in meta["command"] and "--credit own" in meta["command"]
    assert meta["config"]["reward"] == "mission"  # the environment's own accounting
    agent = LearnedAgent.load(out)
    env, team = make_team(f"learned:{out}", "high_accuracy_low_cost", seed=0)
    obs, _ = env.reset(seed=0)
    while env.agents:
        obs, *_ = env.step(team.act(obs))
    assert env.metrics()["duration_steps"] > 0 and agent.metadata["timesteps"] == 2_560


def test_hyper_values_are_read_as_json_else_text():
    """``--hyper KEY=VALUE``: numbers, lists, booleans and null as JSON; other text as text."""
    from regret_search_env.cli.train import hyper_dict, hyper_item

    assert hyper_item("learning_rate=3e-4") == ("learning_rate", 3e-4)
    assert hyper_item("n_steps=32") == ("n_steps", 32)
    assert hyper_item('policy_kwargs={"net_arch": [32, 32]}') == (
        "policy_kwargs",
        {"net_arch": [32, 32]},
    )
    assert hyper_item("normalize_advantage=false") == ("normalize_advantage", False)
    assert hyper_item("target_kl=null") == ("target_kl", None)
    assert hyper_item("activation=tanh") == ("activation", "tanh")
    assert hyper_dict(None) is None
    assert hyper_dict([("gamma", 0.9), ("n_steps", 8)]) == {"gamma": 0.9, "n_steps": 8}


@pytest.mark.slow
def test_hyper_reaches_the_model_and_the_recorded_command(tmp_path):
    """The hyper-parameters train the model, and the recorded command gives them back."""
    out = tmp_path / "p"
    argv = ["train", "--timesteps", "320", "--n-envs", "1", "--checkpoint-freq", "0"]
    argv += ["--no-progress", "--hyper", "n_steps=32", "--hyper", "learning_rate=3e-4"]
    argv += ["--hyper", "batch_size=64", "--out", str(out)]
    proc = _cli(argv)
    assert proc.returncode == 0, proc.stderr
    meta = read_metadata(out)
    hyper = meta["hyperparameters"]
    assert (hyper["n_steps"], hyper["learning_rate"], hyper["batch_size"]) == (32, 3e-4, 64)
    assert (
        "--hyper n_steps=32 --hyper learning_rate=0.0003 --hyper batch_size=64" in (meta["command"])
    )
