"""``regret-search elicit``: the questionnaire, its terminal loop, resuming, and the profile."""

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from regret_search_env.cli import main
from regret_search_env.decision import ExpectedValueModel, RegretModel
from regret_search_env.elicitation.questionnaire import (
    DEFAULT_BLOCKS,
    HINT,
    Block,
    Elicitation,
    SimulatedRespondent,
)
from regret_search_env.elicitation.session import partial_path, run_session

YG = RegretModel.preset("yg")
REPO = Path(__file__).resolve().parents[1]


def env_questions(n=3000, seed=5):
    """Questions as the environment asks them: c_range = |c_w|, p at both ends."""
    rng = np.random.default_rng(seed)
    p = np.concatenate([rng.uniform(0.0, 0.3, n // 2), rng.uniform(0.7, 1.0, n - n // 2)])
    c_h = -rng.uniform(0.0, 30.0, n)
    return p, c_h, -30.0


def agreement(a, b):
    q = env_questions()
    return float(np.mean(a.prefers_human(*q) == b.prefers_human(*q)))


def run(tmp_path, lines, name="p.json", **kw):
    out = tmp_path / name
    stdout = io.StringIO()
    kw.setdefault("n_boot", 10)
    kw.setdefault("interval", "bootstrap")
    rc = run_session(out, io.StringIO("".join(f"{x}\n" for x in lines)), stdout, **kw)
    return rc, out, stdout.getvalue()


# -- the question logic ------------------------------------------------------------------
def test_blocks_are_interleaved_and_bisect():
    s = Elicitation()
    assert s.total == len(DEFAULT_BLOCKS) * 4 and s.done == 0
    first = [s.answer(True) for _ in range(len(DEFAULT_BLOCKS))]
    assert [q.block for q in first] == list(range(len(DEFAULT_BLOCKS)))
    assert all(q.step == 0 for q in first)
    # the first question of each block sits at the middle of its range
    for q, b in zip(first, DEFAULT_BLOCKS, strict=True):
        if b.kind == "probability":
            assert (q.p, q.c_h, q.c_w) == (0.5, b.c_h, b.c_w)
        else:
            assert (q.p, q.c_h, q.c_w) == (b.p, b.c_w / 2, b.c_w)
    # H at p moves a probability block up; H at |c_H| moves a cost block to larger costs
    second = s.next_question()
    assert second.block == 0 and second.p == 0.75
    assert "probability 75.0%" in second.text() and "10.0 points for sure" in second.text()
    s.answer(False)
    assert s.next_question().p == 0.75  # block 1 was answered H too
    cost = Elicitation([Block("cost", -100.0, p=0.5)], steps=3)
    assert [cost.answer(h).c_h for h in (True, False, True)] == [-50.0, -75.0, -62.5]
    assert cost.brackets == [[62.5, 75.0]]


@pytest.mark.parametrize("model", [YG, RegretModel.preset("calibrated"), ExpectedValueModel()])
def test_brackets_hold_the_indifference_points(model):
    """A deterministic respondent: every bracket has H at its low end and R at its high end."""
    s = Elicitation()
    SimulatedRespondent(model).script(s)
    assert s.finished and s.next_question() is None
    for b, (lo, hi) in zip(s.blocks, s.brackets, strict=True):
        # 4 halvings, questions rounded to 0.1% or 0.1 point
        assert hi - lo == pytest.approx((b.span[1] - b.span[0]) / 16, abs=0.1)
        if b.kind == "probability":
            e = model.net_advantage(np.array([lo, hi]), b.c_h, b.c_w, 100.0)
            assert (lo == 0.0 or e[0] > 0) and (hi == 1.0 or e[1] <= 0)
        else:
            e = model.net_advantage(b.p, -np.array([lo, hi]), b.c_w, 100.0)
            assert (lo == 0.0 or e[0] > 0) and (hi == -b.c_w or e[1] <= 0)


def test_state_round_trips_and_refuses_tampering():
    s = Elicitation()
    SimulatedRespondent(YG, tau=0.3, seed=1).script(s)
    state = json.loads(json.dumps(s.state()))
    again = Elicitation.from_state(state)
    assert again.answers == s.answers and again.brackets == s.brackets
    state["answers"][3]["p"] = 0.123
    with pytest.raises(ValueError, match="answer 3"):
        Elicitation.from_state(state, "saved")
    with pytest.raises(ValueError, match="saved"):
        Elicitation.from_state({"answers": []}, "saved")
    with pytest.raises(ValueError, match="complete"):
        s.answer(True)


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"kind": "utility", "c_w": -100.0, "p": 0.5}, "block kind"),
        ({"kind": "cost", "c_w": 10.0, "p": 0.5}, "block c_w"),
        ({"kind": "cost", "c_w": -100.0, "p": 1.0}, "block p"),
        ({"kind": "cost", "c_w": -100.0, "c_h": -5.0}, "block"),
        ({"kind": "probability", "c_w": -100.0, "c_h": -150.0}, "block c_h"),
    ],
)
def test_bad_blocks_name_themselves(kwargs, name):
    with pytest.raises(ValueError, match=f"^{name} = "):
        Block(**kwargs)


# -- the terminal loop -------------------------------------------------------------------
def test_session_recovers_a_noisy_respondent(tmp_path):
    """The yg preset answering with a logistic rule, through a StringIO stdin."""
    lines = SimulatedRespondent(YG, tau=0.3, seed=1).script()
    rc, out, text = run(tmp_path, lines, interval="profile")
    assert rc == 0, text
    assert not partial_path(out).exists()
    profile = json.loads(out.read_text())
    assert profile["model"] == "regret" and len(profile["answers"]) == len(lines) == 72
    assert profile["ev_fit"]["model"] == "ev"
    assert profile["preferred_by_aic"] == "regret" and profile["aic"] < profile["ev_fit"]["aic"]
    for key in ("params", "intervals", "tau", "log_likelihood", "aic", "bic", "instrument"):
        assert key in profile
    model = RegretModel.from_profile(out)
    assert model == RegretModel.from_json(out)
    # identified quantities: the decisions in the environment's situations, and the weight
    assert agreement(model, YG) > 0.93
    for name in ("beta2", "gamma0", "gamma1"):
        lo, hi = profile["intervals"][name]
        assert lo <= getattr(YG, name) <= hi, name
    assert "Profile written to" in text and "[####" in text


def test_session_recovers_a_deterministic_respondent(tmp_path):
    """Answers without noise: the profile intervals hold every parameter set that agrees."""
    calibrated = RegretModel.preset("calibrated")
    rc, out, _ = run(
        tmp_path, SimulatedRespondent(calibrated).script(), weight="prelec", interval="profile"
    )
    assert rc == 0
    profile = json.loads(out.read_text())
    assert profile["weight"] == "prelec" and profile["log_likelihood"] > -1.0
    assert profile["interval_method"] == "profile"
    truth = {
        "alpha2": calibrated.alpha2,
        "alpha3": calibrated.alpha3 / calibrated.alpha1,
        "beta1": calibrated.beta1,
        "beta2": calibrated.beta2,
    }
    for name, value in truth.items():
        lo, hi = profile["intervals"][name]
        assert lo <= value <= hi, name
    assert agreement(RegretModel.from_profile(out), calibrated) > 0.95
    # an expected-value respondent is recognised as one
    rc, out, _ = run(tmp_path, SimulatedRespondent(ExpectedValueModel()).script(), "ev.json")
    assert rc == 0 and json.loads(out.read_text())["preferred_by_aic"] == "ev"


def test_bad_answers_are_asked_again(tmp_path):
    lines = SimulatedRespondent(YG, seed=2).script(Elicitation(steps=1))
    noisy = []
    for i, line in enumerate(lines):
        if i % 3 == 0:
            noisy += ["", "x", "3"]
        noisy.append(line.upper() if i % 2 else f"  {line}  ")
    noisy[-1] = "1" if lines[-1] == "h" else "2"
    rc, out, text = run(tmp_path, noisy, steps=1)
    assert rc == 0, text
    answers = json.loads(out.read_text())["answers"]
    assert [a["choice"].lower() for a in answers] == lines
    assert text.count(HINT) == 3 * len(range(0, len(lines), 3))


def test_cut_session_resumes(tmp_path):
    lines = SimulatedRespondent(YG, tau=0.3, seed=3).script()
    rc, out, text = run(tmp_path, lines[:20])  # end of input after 20 answers
    assert rc == 1 and "Stopped after 20 of 72" in text and not out.exists()
    saved = json.loads(partial_path(out).read_text())
    assert len(saved["answers"]) == 20
    rc, out, text = run(tmp_path, [*lines[20:30], "q"])  # resumes, then quits: status 0
    assert rc == 0 and "Resuming" in text and "20 of 72 answered" in text
    assert "Stopped after 30 of 72" in text and f"regret-search elicit --out {out}" in text
    assert len(json.loads(partial_path(out).read_text())["answers"]) == 30
    rc, out, text = run(tmp_path, lines[30:])
    assert rc == 0 and not partial_path(out).exists()
    full = Elicitation()
    SimulatedRespondent(YG, tau=0.3, seed=3).script(full)
    assert json.loads(out.read_text())["answers"] == full.answers
    # a finished profile is not overwritten by accident; --restart measures again
    rc, _, text = run(tmp_path, lines)
    assert rc == 2 and "--restart" in text
    rc, _, _ = run(tmp_path, lines[:1], restart=True)
    assert rc == 1 and len(json.loads(partial_path(out).read_text())["answers"]) == 1


def test_unreadable_partial_is_reported(tmp_path):
    out = tmp_path / "p.json"
    partial_path(out).write_text("{broken")
    rc, _, text = run(tmp_path, ["h"])
    assert rc == 2 and "cannot resume" in text


def test_tty_progress_uses_rich(tmp_path):
    class Tty(io.StringIO):
        def isatty(self):
            return True

    stdout = Tty()
    rc = run_session(tmp_path / "p.json", io.StringIO("h\n"), stdout, n_boot=10)
    assert rc == 1 and "━" in stdout.getvalue()


# -- the command -------------------------------------------------------------------------
def test_command_line_session(tmp_path):
    """``regret-search elicit`` with piped stdin: a cut session, then its resumption."""
    exe = Path(sys.executable).with_name("regret-search")
    out = tmp_path / "operator.json"
    cmd = [str(exe), "elicit", "--out", str(out), "--steps", "2", "--intervals", "bootstrap"]
    cmd += ["--n-boot", "5"]
    lines = SimulatedRespondent(YG, tau=0.3, seed=4).script(Elicitation(steps=2))
    env = {**os.environ, "PYTHONWARNINGS": "error"}
    cut = subprocess.run(
        cmd, input="x\n" + "\n".join(lines[:10]) + "\n", capture_output=True, text=True, env=env
    )
    assert cut.returncode == 1, cut.stderr
    assert HINT in cut.stdout and "Stopped after 10 of 36" in cut.stdout
    done = subprocess.run(
        cmd, input="\n".join(lines[10:]) + "\n", capture_output=True, text=True, env=env
    )
    assert done.returncode == 0, done.stderr
    assert "Resuming" in done.stdout and "Profile written" in done.stdout
    profile = json.loads(out.read_text())
    assert [a["choice"].lower() for a in profile["answers"]] == lines
    assert isinstance(RegretModel.from_profile(out), RegretModel)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--n-boot", "1", "--intervals", "bootstrap"], "argument --n-boot: 1 is out of range"),
        (["--steps", "0"], "argument --steps: 0 is out of range: expected an integer in [1, 30]"),
        (["--steps", "31"], "argument --steps: 31 is out of range"),
        (["--seed", "-1"], "argument --seed: -1 is out of range: expected an integer >= 0"),
        (["--weight", "linear"], "argument --weight: invalid choice: 'linear'"),
    ],
)
def test_command_line_refuses_bad_options(tmp_path, capsys, args, expected):
    with pytest.raises(SystemExit) as exit_:
        main(["elicit", "--out", str(tmp_path / "p.json"), *args])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and expected in err and err.count("\n") == 1
    assert not (tmp_path / "p.json.partial").exists()


def test_run_session_refuses_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match="n_boot = 1 is out of range"):
        run_session(tmp_path / "p.json", io.StringIO(""), io.StringIO(), n_boot=1)
    with pytest.raises(ValueError, match="steps = 0"):
        run_session(tmp_path / "p.json", io.StringIO(""), io.StringIO(), steps=0)


def test_temporary_files_never_follow_a_planted_symlink(tmp_path):
    """Temporary files have fresh names: a symlink planted at ``PROFILE.json.partial.tmp``
    (or at ``PROFILE.json.tmp``) is neither followed nor written through."""
    target = tmp_path / "victim.txt"
    target.write_text("precious")
    out = tmp_path / "p.json"
    for name in ("p.json.partial.tmp", "p.json.tmp"):
        (tmp_path / name).symlink_to(target)
    lines = SimulatedRespondent(YG, tau=0.3, seed=3).script()
    rc, _, _ = run(tmp_path, lines[:5])
    assert rc == 1 and len(json.loads(partial_path(out).read_text())["answers"]) == 5
    rc, _, _ = run(tmp_path, lines[5:])
    assert rc == 0 and json.loads(out.read_text())["answers"][0]["choice"] in ("H", "R")
    assert target.read_text() == "precious"
    assert all((tmp_path / n).is_symlink() for n in ("p.json.partial.tmp", "p.json.tmp"))
    # no temporary file is left behind
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "p.json",
        "p.json.partial.tmp",
        "p.json.tmp",
        "victim.txt",
    ]


def test_a_symlink_at_the_partial_file_is_replaced_not_followed(tmp_path):
    target = tmp_path / "victim.json"
    target.write_text("precious")
    out = tmp_path / "p.json"
    partial_path(out).symlink_to(tmp_path / "missing.json")  # dangling: a new session
    rc, _, _ = run(tmp_path, ["h", "q"], restart=True)
    assert rc == 0 and not partial_path(out).is_symlink()
    assert not (tmp_path / "missing.json").exists() and target.read_text() == "precious"


@pytest.mark.parametrize(
    ("lines", "reason"),
    [
        (["h"] * 72, "all 72 answers were H"),
        (["r"] * 72, "all 72 answers were R"),
        (["h", "r"] * 36, "tau = 7.28e+08 > 1000"),  # the case: alpha3 ~ 1e6 too
    ],
)
def test_a_degenerate_fit_is_flagged(tmp_path, lines, reason):
    rc, out, text = run(tmp_path, lines, interval="profile")
    assert rc == 0
    warning = [line for line in text.splitlines() if line.startswith("WARNING: degenerate")]
    assert len(warning) == 1 and reason in warning[0] and "alpha3 = " in warning[0]
    assert "--restart" in warning[0] or "expected value describes" in warning[0]
    profile = json.loads(out.read_text())
    assert profile["degenerate"] is True
    assert any(reason in r for r in profile["degenerate_reasons"])


def test_a_consistent_person_is_not_flagged(tmp_path):
    people = [
        (RegretModel.preset("calibrated"), None),
        (YG, None),
        (ExpectedValueModel(), None),
        (RegretModel.preset("calibrated"), 0.3),
    ]
    for i, (model, tau) in enumerate(people):
        lines = SimulatedRespondent(model, tau=tau, seed=1).script()
        rc, out, text = run(tmp_path, lines, name=f"p{i}.json", interval="profile")
        assert rc == 0 and "WARNING" not in text
        profile = json.loads(out.read_text())
        assert profile["degenerate"] is False and profile["degenerate_reasons"] == []


def test_regret_profile_drives_run_and_bench(tmp_path, capsys):
    """--regret-profile gives a team that decides like the measured person."""
    from regret_search_env.cli import main
    from regret_search_env.decision import RegretModel
    from regret_search_env.experiments.bench import load_runs

    person = RegretModel(1.0, 2.0, 0.3, 0.7, 0.5)
    profile = tmp_path / "person.json"
    person.to_json(profile)
    assert (
        main(
            [
                "run",
                "--scenario",
                "low_accuracy_high_cost",
                "--seed",
                "2",
                "--regret-profile",
                str(profile),
            ]
        )
        == 0
    )
    assert "team_cost" in capsys.readouterr().out
    out = tmp_path / "bench"
    assert (
        main(
            [
                "bench",
                "--scenario",
                "low_accuracy_high_cost",
                "--teams",
                "regret",
                "--seeds",
                "1",
                "--jobs",
                "1",
                "--regret-profile",
                str(profile),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    config = json.loads((out / "config.json").read_text())
    assert config["regret_params"] == person.params() and config["regret_preset"] is None
    from regret_search_env.agents import make_team, run_episode

    env, agent = make_team("regret", "low_accuracy_high_cost", regret_model=person)
    assert env.station_model == person and agent.model == person
    recorded = load_runs(out / "runs.jsonl")[0]["metrics"]
    assert {k: recorded[k] for k in run_episode(env, agent, seed=10_000)} == env.metrics()
