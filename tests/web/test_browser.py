"""The page in a real browser (headless Chromium under Selenium), end to end.

``cip-bt teach --web`` runs in a process of its own; the test opens its page, sees the
camera's frames change, lets the scripted demonstrator give the first demonstration,
runs the heavy box, sees the robot's question at the anomaly, answers "extend", starts
the recording, teleoperates the hand up with the keyboard, stops the recording, and sees
the revision and the task graph's SVG change; the browser's console has no error. It
keeps screenshots in its tmp dir (scripts/web_page.py makes docs/images/web.png).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))
import web_page  # noqa: E402

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not web_page.have_chromium(),
                       reason="needs Debian's chromium and chromium-driver"),
]


def _say(text: str) -> None:
    print(f"[browser] {text}", flush=True)


def _frames(driver) -> int:
    return int(driver.execute_script("return window.cipStats.frames"))


def _revision(driver) -> str:
    return driver.find_element("id", "revision").text


def _teleoperate(driver) -> None:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.keys import Keys

    body = driver.find_element("tag name", "body")
    body.send_keys(Keys.ENTER)  # start the recording
    web_page.wait_for(
        lambda: driver.execute_script("return window.cipPage.state.teleop.recording"),
        what="the recording")
    _say("recording; holding R (up) for 1.5 s, then W (forward) for 0.5 s")
    ActionChains(driver).key_down("r").pause(1.5).key_up("r").perform()
    ActionChains(driver).key_down("w").pause(0.5).key_up("w").perform()
    commands = driver.execute_script("return window.cipPage.state.teleop.commands")
    body.send_keys(Keys.ENTER)  # stop it
    web_page.wait_for(
        lambda: not driver.execute_script("return window.cipPage.state.teleop.recording"),
        what="the end of the recording")
    _say(f"recording stopped after {commands} teleoperation commands")
    assert commands >= 5


def test_teach_from_the_page_end_to_end(tmp_path):
    process, url = web_page.start_teaching(tmp_path / "out")
    driver = web_page.chromium(tmp_path / "profile")
    try:
        driver.get(url)
        _say(f"opened {url}")
        web_page.answer(driver, "script", kind="demonstration")
        _say("answered the demonstration question: script")
        first = web_page.wait_for(lambda: _frames(driver) >= 1, what="a frame")
        shown = driver.find_element("id", "camera").get_attribute("src")
        web_page.wait_for(lambda: _frames(driver) >= first + 3, what="frames changing")
        assert driver.find_element("id", "camera").get_attribute("src") != shown
        _say(f"camera frames change ({_frames(driver)} shown so far)")

        web_page.answer(driver, "run:wide-heavy", kind="next")
        assert _revision(driver) == "1"
        _say("revision 1; running wide-heavy")
        web_page.wait_for(lambda: web_page.question_kind(driver) == "anomaly",
                          what="the anomaly question")
        text = driver.find_element("id", "question-text").text
        trace = driver.execute_script("return window.cipPage.trace")
        assert "anomaly" in text and trace["anomaly"] is not None and len(trace["rows"]) > 30
        choices = [b.get_attribute("data-choice")
                   for b in driver.find_elements("css selector", "#answers button")]
        assert choices == ["extend", "refine_user", "refine_auto", "abort"]
        _say(f"the robot asks: {text!r}; buttons {choices}")
        driver.save_screenshot(str(tmp_path / "web-question.png"))
        graph_before = driver.find_element("id", "graph").get_attribute("innerHTML")

        web_page.answer(driver, "extend", kind="anomaly")
        web_page.wait_for(lambda: web_page.question_kind(driver) == "demonstration",
                          what="the demonstration question")
        _teleoperate(driver)
        web_page.wait_for(lambda: _revision(driver) == "2", what="revision 2")
        web_page.wait_for(lambda: driver.execute_script(
            "return document.getElementById('node-ds1') !== null"), what="ds1 in the graph")
        assert driver.find_element("id", "graph").get_attribute("innerHTML") != graph_before
        _say("revision 2; the graph's SVG now has the decision state ds1")
        while web_page.wait_for(lambda: web_page.question_kind(driver)) == "merge":
            web_page.answer(driver, "no", kind="merge")
            _say("declined the merge offer")
        time.sleep(0.5)
        driver.save_screenshot(str(tmp_path / "web.png"))
        errors = web_page.console_errors(driver)
        assert errors == [], errors
        _say("no errors in the browser console; screenshots in the test's tmp dir")
        web_page.answer(driver, "quit", kind="next", settle=False)
        assert process.wait(120) == 0
        assert (tmp_path / "out" / "graph" / "graph.yaml").is_file()
        _say("quit from the page: the session saved the graph and exited with 0")
    finally:
        driver.quit()
        if process.poll() is None:
            process.terminate()
            process.wait(60)
