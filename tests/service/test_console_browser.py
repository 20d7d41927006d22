"""The web console in a real headless Chromium (Debian's chromium and
chromium-driver, driven by Selenium): send a request, see its steps appear,
press the e-stop, see the devices halted. With ``OMNIACT_CONSOLE_SCREENSHOTS=DIR``
it also writes the screenshots that docs/service.md shows."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest

pytest.importorskip("fastapi", reason="needs the serve extra: pip install 'omniact-sdk[serve]'")
pytest.importorskip("omniact_bench", reason="the embedded default ships with omniact-bench")
pytest.importorskip("mujoco", reason="the embedded default simulates with MuJoCo")
webdriver = pytest.importorskip("selenium.webdriver", reason="needs selenium (the core's test extra)")

from ._client import Served, deployment_file  # noqa: E402

pytestmark = [pytest.mark.sim, pytest.mark.slow]

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture
def browser():
    if not CHROMIUM or not DRIVER:
        pytest.skip("Debian's chromium and chromium-driver are not installed (scripts/setup.sh installs them as root)")
    from selenium.webdriver.chrome.service import Service as DriverService

    profile = tempfile.mkdtemp(prefix="omniact-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    # A closed network: no background fetches, updates, sync or first-run pages (they only flood errors).
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage",
                 f"--user-data-dir={profile}", "--window-size=1280,900"):
        options.add_argument(flag)
    os.environ.setdefault("SE_OFFLINE", "true")  # never let Selenium Manager look for drivers online
    driver = webdriver.Chrome(options=options, service=DriverService(executable_path=DRIVER))
    driver.set_page_load_timeout(60)
    yield driver
    driver.quit()
    shutil.rmtree(profile, ignore_errors=True)


def test_console_request_steps_and_estop(tmp_path: Path, browser) -> None:
    from selenium.common.exceptions import StaleElementReferenceException
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    shots = os.environ.get("OMNIACT_CONSOLE_SCREENSHOTS")
    served = Served(deployment_file(tmp_path), tmp_path / "runs").start()
    try:
        browser.get(served.url + "/")
        # The page rebuilds its device table on each update: an element read mid-rebuild is stale; read again.
        wait = WebDriverWait(browser, 120, poll_frequency=0.2, ignored_exceptions=(StaleElementReferenceException,))
        wait.until(lambda d: d.find_element(By.ID, "stream").text == "live")
        wait.until(lambda d: d.find_elements(By.CSS_SELECTOR, "#devices tr[data-device='arm']"))
        assert "ready" in wait.until(lambda d: d.find_element(By.ID, "ready").text != "readiness …"
                                     and d.find_element(By.ID, "ready").text)

        box = browser.find_element(By.ID, "text")
        box.send_keys("Pick up the pillbox from the tray and put it into the basket.")
        browser.find_element(By.CSS_SELECTOR, "#ask button").click()
        # The steps come in over the event stream: the pick with its verdict and its frames.
        step = wait.until(lambda d: [li for li in d.find_elements(By.CSS_SELECTOR, "#timeline li.step")
                                     if "pick_and_place: OK" in li.text])[0]
        assert "monitor" in step.text and "achieved True" in step.text.replace("true", "True")
        assert step.find_elements(By.CSS_SELECTOR, ".frames img")
        wait.until(lambda d: any(li.get_attribute("data-kind") == "ended"
                                 for li in d.find_elements(By.CSS_SELECTOR, "#timeline li")))
        wait.until(lambda d: "tokens" in d.find_element(By.ID, "memory").text)
        if shots:
            Path(shots).mkdir(parents=True, exist_ok=True)
            browser.save_screenshot(str(Path(shots) / "service-console.png"))

        browser.find_element(By.ID, "estop").click()
        wait.until(lambda d: d.find_element(By.TAG_NAME, "body").get_attribute("data-estop") == "latched")
        state = browser.execute_script(  # one read of the whole table, in the page
            "return Object.fromEntries([...document.querySelectorAll('#devices tbody tr')]"
            ".map(tr => [tr.dataset.device, tr.cells[1].textContent]))")
        assert state["arm"] == state["gripper"] == state["base"] == "inactive", state
        status, devices = served.call("GET", "/v1/devices")  # the page shows what the service says
        assert devices["estop"]["latched"] is True and devices["devices"]["arm"]["lifecycle"] == "inactive"
        if shots:
            browser.save_screenshot(str(Path(shots) / "service-console-estop.png"))
        browser.find_element(By.ID, "reset").click()
        wait.until(lambda d: d.find_element(By.TAG_NAME, "body").get_attribute("data-estop") == "clear")
    finally:
        assert served.stop() == 0
