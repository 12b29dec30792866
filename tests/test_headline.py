"""The README's headline caption states what the current planner does (issue 13, item 9):
docs/make_headline.py writes it; this re-plans with the same seed and compares, without
rendering (the picture is redrawn by running the script)."""

from __future__ import annotations

import importlib.util

import pytest

from conftest import REPO


@pytest.fixture(scope="module")
def headline():
    spec = importlib.util.spec_from_file_location("make_headline", REPO / "docs" / "make_headline.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_readme_caption_agrees_with_the_plan(headline):
    block = headline.readme_block((REPO / "README.md").read_text())
    plan = headline.make_plan()
    assert plan.solved
    n, seconds = headline.caption_figures(block)
    stale = "the README's headline is stale: run python docs/make_headline.py"
    assert n == len(plan.skills), stale
    assert seconds == round(plan.duration, 2), stale
    assert block == headline.headline_block(plan), stale
    assert (REPO / headline.IMAGE.relative_to(REPO)).is_file()


def test_the_script_checks_without_rendering(headline, monkeypatch):
    monkeypatch.setattr(headline, "render", lambda plan: pytest.fail("--check must not render"))
    assert headline.main(["--check"]) == 0
