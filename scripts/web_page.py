"""Drive the page of ``cip-bt teach --web`` in headless Chromium; regenerate docs/images/web.png.

The helpers here are shared by the browser test (tests/web/test_browser.py) and the
benchmark (benchmarks/web.py): Debian's ``chromium`` and ``chromium-driver`` driven by
Selenium, and a teaching session started as ``cip-bt teach --web`` in a process of its
own.

Run: ``PYTHONPATH=. python scripts/web_page.py [--out docs/images/web.png]``: teaches
box sorting from the page (a scripted first demonstration, then the heavy box) and takes
the screenshot at the robot's question.
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--disable-dev-shm-usage", "--window-size=1600,1150",
)


def have_chromium() -> bool:
    """Whether Debian's chromium and chromium-driver are installed."""
    return Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()


def chromium(profile: str | Path) -> Any:
    """A headless Chromium under Selenium, with a fresh profile and its console kept."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={profile}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_teaching(out: Path, *, scene: str = "box-sorting", speed: float = 0.0,
                   seed: int = 0, timeout: float = 180.0) -> tuple[subprocess.Popen, str]:
    """``cip-bt teach --web`` in a process of its own; returns it and the page's URL."""
    command = [
        sys.executable, "-m", "cip_bt.cli", "teach", "--scene", scene, "--seed", str(seed),
        "--out", str(out), "--web", "--web-port", "0", "--web-speed", str(speed),
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    # a test runner's worker may ignore SIGINT, and an ignored signal stays ignored
    # across exec: the session gets Ctrl-C as a terminal would give it
    process = subprocess.Popen(command, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, bufsize=1,
                               preexec_fn=_default_sigint)
    lines: list[str] = []
    found = threading.Event()

    def drain() -> None:  # a full pipe would block the session's prints
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line.rstrip("\n"))
            if "serving on " in line:
                found.set()

    threading.Thread(target=drain, daemon=True).start()
    if not found.wait(timeout):
        process.kill()
        raise RuntimeError("cip-bt teach --web did not say where it serves:\n" +
                           "\n".join(lines))
    process.lines = lines  # type: ignore[attr-defined]  # the session's transcript
    url = next(x for x in lines if "serving on " in x)
    return process, url.split("serving on ", 1)[1].strip()


def wait_for(condition: Callable[[], Any], *, timeout: float = 300.0, what: str = "") -> Any:
    """Poll ``condition`` until it returns something true; return that."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            value = condition()
        except Exception:  # noqa: BLE001 - the page is still loading, say
            value = None
        if value:
            return value
        time.sleep(0.1)
    raise TimeoutError(f"timed out waiting for {what or condition}")


def question_kind(driver: Any) -> str | None:
    """The kind of the question the page shows, or None."""
    return driver.execute_script(
        "const q = window.cipPage.state && window.cipPage.state.question;"
        "return q && document.querySelector('#answers button') ? q.kind : null;"
    )


def answer(driver: Any, choice: str, *, kind: str, timeout: float = 300.0,
           settle: bool = True) -> None:
    """Wait for a question of ``kind`` on the page and click the button of ``choice``;
    with ``settle``, wait until the page took the answer (not after "quit": the server
    stops)."""
    from selenium.webdriver.common.by import By

    wait_for(lambda: question_kind(driver) == kind, timeout=timeout, what=f"a {kind} question")
    button = wait_for(
        lambda: driver.find_element(By.CSS_SELECTOR, f'#answers button[data-choice="{choice}"]'),
        what=f"the {choice} button",
    )
    button.click()
    if settle:
        wait_for(lambda: question_kind(driver) != kind or _asked_again(driver),
                 what=f"the {kind} question answered")


def _asked_again(driver: Any) -> bool:
    return bool(driver.execute_script(
        "return document.querySelectorAll('#answers button:disabled').length === 0"))


def console_errors(driver: Any) -> list[str]:
    """The browser console's errors since the last call."""
    return [e["message"] for e in driver.get_log("browser") if e["level"] == "SEVERE"]


def screenshot_at_question(out_png: Path) -> None:
    """Teach box sorting from the page until the heavy box's question; screenshot it."""
    with tempfile.TemporaryDirectory(prefix="cip-bt-web-") as tmp:
        process, url = start_teaching(Path(tmp) / "out")
        driver = chromium(Path(tmp) / "profile")
        try:
            driver.get(url)
            answer(driver, "script", kind="demonstration")
            answer(driver, "run:wide-heavy", kind="next")
            wait_for(lambda: question_kind(driver) == "anomaly", what="the anomaly")
            time.sleep(1.0)  # the last frames and plots
            out_png.parent.mkdir(parents=True, exist_ok=True)
            driver.save_screenshot(str(out_png))
            answer(driver, "abort", kind="anomaly")
            answer(driver, "quit", kind="next", settle=False)
            process.wait(60)
        finally:
            driver.quit()
            if process.poll() is None:
                process.terminate()
                process.wait(60)


def main() -> None:
    """Regenerate the README's screenshot of the page."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "images" / "web.png"))
    screenshot_at_question(Path(parser.parse_args().out))
    print(f"wrote {parser.parse_args().out}")


if __name__ == "__main__":
    main()
