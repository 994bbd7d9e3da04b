"""The page of ``envlex serve`` and ``report.html`` in a real browser (Debian's Chromium,
driven by Selenium through the system chromedriver), used as a person would.

Screenshots go to ``build/screenshots/`` (``make screenshot`` copies the page's to docs/).
The tests skip, saying why, only where no Chromium or driver is installed.
"""

from __future__ import annotations

import os
import shutil

import pytest

from envlex.config import PROJECT_ROOT
from envlex.report.html import write_report
from envlex.world.simulator import default_simulator

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
DRIVER = shutil.which("chromedriver")
SHOTS = PROJECT_ROOT / "build" / "screenshots"
KETTLE = "Fill the kettle with water and put it on the stove"
# No background connections (this machine's network is closed), no first-run or sync work.
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
)

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(
        CHROMIUM is None or DRIVER is None,
        reason="no browser: Debian's chromium and chromium-driver are not installed "
        "(make setup installs them with apt-get as root)",
    ),
]


@pytest.fixture(scope="module")
def browser(tmp_path_factory):  # type: ignore[no-untyped-def]
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    os.environ.setdefault("SE_AVOID_STATS", "true")
    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}")
    opts.add_argument("--window-size=1280,1000")
    driver = webdriver.Chrome(service=Service(str(DRIVER)), options=opts)
    driver.set_page_load_timeout(120)
    yield driver
    driver.quit()


def full_page_screenshot(driver, name: str, most: int = 2600):  # type: ignore[no-untyped-def]
    for _ in range(2):  # a wider window reflows the page: measure again after resizing
        height = driver.execute_script("return document.documentElement.scrollHeight")
        driver.set_window_size(1280, min(max(int(height) + 140, 800), most))
    SHOTS.mkdir(parents=True, exist_ok=True)
    path = SHOTS / name
    assert driver.save_screenshot(str(path))
    driver.set_window_size(1280, 1000)
    return path


def run_on_demo_home(browser, served, text: str):  # type: ignore[no-untyped-def]
    """Type ``text`` for the bundled home env-home and press Run, as a person would; the wait."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec
    from selenium.webdriver.support.ui import Select, WebDriverWait

    browser.get(served.url + "/")
    wait = WebDriverWait(browser, 300)
    wait.until(
        ec.presence_of_element_located((By.CSS_SELECTOR, "#where option[value='home:env-home']"))
    )
    Select(browser.find_element(By.ID, "where")).select_by_value("home:env-home")
    box = browser.find_element(By.ID, "text")
    box.clear()
    box.send_keys(text)
    browser.find_element(By.ID, "run").click()
    return wait


def test_page_runs_the_kettle_instruction_on_the_demo_home(browser, served) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec

    wait = run_on_demo_home(browser, served, KETTLE)
    wait.until(ec.visibility_of_element_located((By.CSS_SELECTOR, "#plan li")))
    plan = [li.text for li in browser.find_elements(By.CSS_SELECTOR, "#plan li")]
    assert plan and plan != ["(no actions)"] and all(" " in a or a for a in plan)
    assert any(a.startswith("moveto ") for a in plan)
    assert any("Kettle" in a for a in plan)
    clauses = browser.find_elements(By.CSS_SELECTOR, "#clauses .clause")
    assert len(clauses) == 2
    assert clauses[0].find_element(By.CSS_SELECTOR, ".postcondition").text.startswith("(")
    assert clauses[0].find_element(By.CSS_SELECTOR, ".origin").text
    assert browser.find_element(By.ID, "error").text == ""
    wait.until(
        lambda d: d.execute_script(
            "const i = document.querySelector('#picture img');"
            "return i && i.complete && i.naturalWidth > 0"
        )
    )
    width = browser.execute_script("return document.querySelector('#picture img').naturalWidth")
    assert width > 200
    assert browser.find_element(By.CSS_SELECTOR, "#net-change li.added").is_displayed()
    links = [
        a.get_attribute("href") for a in browser.find_elements(By.CSS_SELECTOR, "#downloads a")
    ]
    assert any(h.endswith("/files/domain.pddl") for h in links)
    assert any(h.endswith("/files/clause-01.pddl") for h in links)
    path = full_page_screenshot(browser, "serve-page.png")
    assert path.stat().st_size > 20_000


def test_page_says_which_clause_was_skipped_and_why(browser, served) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec

    wait = run_on_demo_home(browser, served, "Take the mug but do not open the fridge")
    wait.until(ec.visibility_of_element_located((By.CSS_SELECTOR, "#clauses .skipped")))
    clauses = browser.find_elements(By.CSS_SELECTOR, "#clauses .clause")
    assert len(clauses) == 2
    assert clauses[0].find_element(By.CSS_SELECTOR, ".postcondition").text.startswith("(")
    note = clauses[1].find_element(By.CSS_SELECTOR, ".skipped").text
    assert note.startswith("skipped: the text says not to") and "fridge" in note
    assert not clauses[1].find_elements(By.CSS_SELECTOR, ".warn")
    assert "1 skipped" in browser.find_element(By.ID, "summary").text
    plan = [li.text for li in browser.find_elements(By.CSS_SELECTOR, "#plan li")]
    assert plan and not any(a.startswith("open ") for a in plan)
    full_page_screenshot(browser, "serve-page-skipped.png")


def test_page_shows_a_bad_upload_with_its_location(browser, served, tmp_path) -> None:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support import expected_conditions as ec
    from selenium.webdriver.support.ui import Select, WebDriverWait

    bad = tmp_path / "mine.json"
    bad.write_text('{"objects": [{"name": "Mug_1", "affordances": ["IsFlyable"]}]}')
    browser.get(served.url + "/")
    wait = WebDriverWait(browser, 120)
    wait.until(ec.presence_of_element_located((By.CSS_SELECTOR, "#where option[value='upload']")))
    Select(browser.find_element(By.ID, "where")).select_by_value("upload")
    browser.find_element(By.ID, "upload").send_keys(str(bad))
    browser.find_element(By.ID, "text").send_keys("take the mug")
    browser.find_element(By.ID, "run").click()
    wait.until(lambda d: d.find_element(By.ID, "error").text)
    msg = browser.find_element(By.ID, "error").text
    assert msg.startswith("environment: objects[0] (Mug_1).affordances[0]: unknown affordance")


def test_report_html_opens_with_table_and_a_text_section(browser, demo_results, tmp_path) -> None:
    from selenium.webdriver.common.by import By

    directory, examples = demo_results
    page = write_report(directory, examples, default_simulator(), out=tmp_path / "report.html")
    browser.get(page.as_uri())
    rows = browser.find_elements(By.CSS_SELECTOR, "#table3 tr")
    from envlex.evaluation.rows import ROWS

    assert len(rows) == 1 + len(ROWS)  # header + every row of Table 3, run or not
    full = browser.find_element(By.CSS_SELECTOR, "#table3 tr[data-system='full']")
    assert full.is_displayed() and full.text.startswith("Full model")
    assert browser.find_element(By.CSS_SELECTOR, ".plot svg").is_displayed()
    section = browser.find_element(By.ID, "text-2")
    cells = section.find_elements(By.CSS_SELECTOR, "tr.op-match td")
    assert cells and not cells[0].is_displayed()  # closed until opened
    section.find_element(By.TAG_NAME, "summary").click()
    assert cells[0].is_displayed()
    assert examples["2"].text in section.text
    systems = section.find_elements(By.CSS_SELECTOR, ".system")
    assert [s.get_attribute("data-system") for s in systems] == ["veil", "full"]
    assert "changes: A (predicted)" in systems[1].text
    full_page_screenshot(browser, "report.png")
