"""``sparus-gym list agents``: scores only where they were measured on the suites' current maps."""

from __future__ import annotations

import dataclasses

from sparus_gym.agents import agent_env_kwargs, agent_names, agent_scores

from sparus_gym.evaluation import listing
from sparus_gym.maps import load_suite


def _line(name: str) -> str:
    return dict(listing.shipped(["agents"])[0][1])[name]


def _on_today_s_dwa(name: str) -> bool:
    from sparus_gym.planning.move_base import stack_digest

    drives_on_dwa = (agent_env_kwargs(name) or {}).get("action_mode") == "dwa-residual"
    return not drives_on_dwa or (agent_scores(name) or {}).get("dwa_stack") == stack_digest()


def test_list_shows_an_agent_s_scores_only_on_the_suites_whose_maps_they_were_measured_on():
    for name in filter(_on_today_s_dwa, agent_names()):
        scores = agent_scores(name)
        assert scores is not None, name
        line = _line(name)
        for suite, s in scores["suites"].items():
            shown = f"{suite} {s['success_rate']:.2f}" in line
            assert shown == (s["suite_version"] == load_suite(suite).version), (name, suite)
            assert shown or ("not scored on the current maps of" in line and suite in line)
        assert scores["version"] in line


def test_a_score_of_a_suite_whose_maps_have_changed_is_not_shown_under_its_name(monkeypatch):
    def newer(name):
        suite = load_suite(name)
        return dataclasses.replace(suite, version=suite.version + 1) if name == "traps-eval" else suite

    monkeypatch.setattr("sparus_gym.maps.load_suite", newer)
    name = next(filter(_on_today_s_dwa, agent_names()))
    line = _line(name)
    assert "traps-eval 0." not in line and "traps-eval 1." not in line
    assert "not scored on the current maps of traps-eval" in line
    assert f"rocks-eval {agent_scores(name)['suites']['rocks-eval']['success_rate']:.2f}" in line


def test_an_agent_that_drives_on_the_dwa_shows_scores_only_of_the_dwa_stack_they_were_measured_on(monkeypatch):
    scores = agent_scores("ppo-dwa-residual")
    assert scores is not None
    monkeypatch.setattr("sparus_gym.planning.move_base.stack_digest", lambda: "measured-on")
    monkeypatch.setattr("sparus_gym.agents.agent_scores", lambda name: {**scores, "dwa_stack": "measured-on"})
    line = _line("ppo-dwa-residual")
    assert f"rocks-eval {scores['suites']['rocks-eval']['success_rate']:.2f}" in line
    monkeypatch.setattr("sparus_gym.planning.move_base.stack_digest", lambda: "changed-since")
    line = _line("ppo-dwa-residual")
    assert "not scored with today's DWA" in line and "rocks-eval 1." not in line and "rocks-eval 0." not in line
