"""The viewer in headless Chromium (Debian's `chromium`, driven by Playwright) against a stack this
module starts: the five services, a worker and an embedded Redis on free ports (the launcher's
start_stack). Screenshots go to $ROBOGPT_ARTIFACTS or tests/viewer/artifacts."""

from __future__ import annotations

import json
import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.viewer.conftest import TRAJECTORY, write_evaluation

CHROMIUM = os.environ.get("ROBOGPT_CHROMIUM", "/usr/bin/chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]

sync_api = pytest.importorskip("playwright.sync_api", reason="playwright is in the cli[test] extra (scripts/bootstrap)")
if not shutil.which(CHROMIUM):
    pytest.skip(f"no Chromium at {CHROMIUM} (scripts/test installs Debian's chromium)", allow_module_level=True)

pytestmark = pytest.mark.timeout(240)


@pytest.fixture(scope="module")
def stack(tmp_path_factory: pytest.TempPathFactory, live_run) -> Iterator[str]:
    from robogpt_cli.launcher import start_stack, stop_stack

    home = tmp_path_factory.mktemp("viewer-stack")
    evals = home / "evals"
    write_evaluation(evals / "run1", live_run)
    env = {"ORCHESTRATOR_EVAL_DIRS": json.dumps([str(evals)]), "HF_HUB_OFFLINE": "1", "TRANSFORMERS_OFFLINE": "1"}
    state = start_stack(home=home, redis_url=None, base_port=0, timeout=150, extra_env=env, workers=1)
    try:
        yield state.urls()["orchestrator"]
    finally:
        stop_stack(home, state)


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, artifacts: Path):
    context = browser.new_context(viewport={"width": 1440, "height": 900})
    page = context.new_page()
    errors: list[str] = []
    page.on("pageerror", lambda exc: errors.append(str(exc)))
    yield page
    context.close()
    assert errors == [], f"JavaScript errors: {errors}"


def counter(page) -> tuple[int, int]:
    m = re.match(r"Step (\d+) / (\d+)", page.locator("#step-counter").inner_text())
    assert m, page.locator("#step-counter").inner_text()
    return int(m[1]), int(m[2])


def test_start_an_episode_from_the_form_follow_it_live_then_replay_it(stack, page, artifacts):
    page.goto(stack + "/")
    page.select_option("#task", f"trajectory:{TRAJECTORY}")
    assert page.input_value("#instruction")  # prefilled from the trajectory's annotation
    page.fill("#instruction", "Put the soap bottle in the cabinet under the sink.")
    assert page.input_value("#steps") == ""  # step-by-step instructions only when asked for
    page.click("#fill-steps")
    steps = [s for s in page.input_value("#steps").split("\n") if s.strip()]
    assert len(steps) >= 2
    page.select_option("#planner", "template")
    page.fill("#max-steps", "40")
    page.screenshot(path=artifacts / "01-index.png", full_page=True)
    page.click("#start")
    page.wait_for_url(re.compile(r".*/episodes/[0-9a-f]+/view$"), timeout=15_000)
    episode_id = page.url.rsplit("/", 2)[-2]
    assert httpx.get(f"{stack}/episodes/{episode_id}").json()["step_instructions"] == [s.strip() for s in steps]

    page.wait_for_selector("#plan li:not(.none)", timeout=60_000)  # the plan appears (SSE `plan`)
    page.wait_for_function("() => /Step \\d+ \\/ ([5-9]|\\d\\d+)/.test(document.querySelector('#step-counter').textContent)",
                           timeout=60_000)
    first = counter(page)
    page.wait_for_function(f"() => Number(document.querySelector('#step-slider').max) > {first[1]}", timeout=30_000)
    assert counter(page)[1] > first[1]  # the counter keeps advancing without a reload
    page.wait_for_selector("#view-rgb", state="visible")
    assert page.locator("#waiting").is_hidden()
    page.screenshot(path=artifacts / "02-live.png", full_page=True)

    # the episode ends by itself (40 steps): final metrics without a reload
    page.wait_for_function("() => ['succeeded','failed'].includes(document.querySelector('#status').textContent)",
                           timeout=90_000)
    page.wait_for_selector("#metrics dt:text('GC')", timeout=15_000)
    steps = httpx.get(f"{stack}/episodes/{episode_id}").json()["steps_taken"]
    assert counter(page)[1] == steps

    # replay: the slider goes back to any step; its frame is the replayed one
    slider = page.locator("#step-slider")
    slider.focus()
    page.keyboard.press("Home")
    for _ in range(3):
        page.keyboard.press("ArrowRight")
    # a frame is shown once its images have loaded (`complete` can be true a moment before the load
    # event); its log row is marked in the same turn
    page.wait_for_function("() => document.querySelector('#view-rgb').src.endsWith('/frames/3/rgb.png')"
                           " && document.querySelector('#view-rgb').complete"
                           " && document.querySelector('#log tr.current td')?.textContent === '3'", timeout=30_000)
    assert counter(page)[0] == 3
    assert page.locator("#log tr.current td").first.inner_text() == "3"
    assert page.locator("#map polygon.agent").count() == 1 and page.locator("#map circle.obj").count() > 0
    page.screenshot(path=artifacts / "03-replay-step-3.png", full_page=True)
    info = httpx.get(f"{stack}/episodes/{episode_id}/frames/{steps}").json()
    assert info["diverged_at"] is None  # replaying the worker's actions reproduced every recorded pose and outcome


def test_comparison_view_links_a_failed_episode_to_its_replay(stack, page, artifacts):
    page.goto(stack + "/")
    page.click("a[href='/evaluations/run1/view']")
    page.wait_for_selector("svg.bars rect title", state="attached")
    assert page.locator("table.list tbody tr th[scope=row]").all_inner_texts() == ["full", "no-replan"]
    page.check("#failed-only")
    assert page.locator("#eval-rows tbody tr:visible").count() == 2
    page.screenshot(path=artifacts / "04-evaluation.png", full_page=True)
    page.locator("#eval-rows tbody tr.failed a", has_text="replay").first.click()
    page.wait_for_url(re.compile(r".*/evaluations/run1/episodes/1/view$"))
    page.wait_for_function("() => document.querySelector('#view-rgb').complete"
                           " && document.querySelector('#view-rgb').naturalWidth === 300", timeout=30_000)
    assert counter(page) == (0, 6)
    page.locator("#step-slider").focus()
    page.keyboard.press("End")
    page.wait_for_function("() => document.querySelector('#view-rgb').src.endsWith('/frames/6/rgb.png')", timeout=30_000)
    assert "Table → Desk (0.83)" in page.locator("#replans").inner_text()
    assert page.locator("#plan li.current").inner_text() == "Navigate Table"
    page.screenshot(path=artifacts / "05-evaluation-replay.png", full_page=True)


def test_not_found_and_no_frames_pages(stack, page, artifacts):
    response = page.goto(stack + "/episodes/0123456789abcdef/view")
    assert response.status == 404 and "There is no episode" in page.inner_text("main")
    page.screenshot(path=artifacts / "06-not-found.png")
    r = httpx.post(f"{stack}/episodes", json={"instruction": "hello", "options": {"planner_backend": "template"},
                                              "task": {"kind": "alfred", "trajectory": TRAJECTORY}})
    page.goto(f"{stack}/episodes/{r.json()['episode_id']}/view")
    page.wait_for_function("() => document.querySelector('#status').textContent === 'failed'", timeout=30_000)
    assert page.locator("#waiting").is_visible() and page.locator("#view-rgb").is_hidden()
    assert "unplannable_instruction" in page.inner_text("#metrics")
    page.screenshot(path=artifacts / "07-no-frames.png", full_page=True)
