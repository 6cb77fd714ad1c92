"""End to end in headless Chromium (Debian's chromium and chromedriver, driven by Selenium): the page of
``python interact.py`` in its three modes (training, generation, find with its clarification question), and a
``kill -9`` of the server during an update.

``LSP_SCREENSHOTS=1`` also writes the screenshots of the README (docs/images/interactive_*.png).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

from lsp_torch.config import PROJECT_ROOT

pytestmark = pytest.mark.slow
CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start_server(tmp: Path, port: int, *extra: str) -> subprocess.Popen:
    cmd = [sys.executable, "interact.py", "data=synthetic", "data.generator.scenes=6",
           f"paths.cache_dir={tmp / 'cache'}", f"log_dir={tmp / 'log'}", f"port={port}", "speak=false",
           *extra]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=PROJECT_ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    deadline = time.time() + 180
    while time.time() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"interact.py exited: {proc.stdout.read().decode()[-3000:]}")  # type: ignore[union-attr]
        try:
            if httpx.get(f"http://127.0.0.1:{port}/api/status", timeout=2).status_code == 200:
                return proc
        except httpx.HTTPError:
            time.sleep(0.5)
    proc.kill()
    raise RuntimeError("interact.py did not start")


@pytest.fixture(scope="module")
def server(tmp_path_factory):  # type: ignore[no-untyped-def]
    tmp = tmp_path_factory.mktemp("interact")
    port = _free_port()
    proc = start_server(tmp, port)
    yield f"http://127.0.0.1:{port}", tmp
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()


@pytest.fixture(scope="module")
def browser():  # type: ignore[no-untyped-def]
    if not (shutil.which(CHROMIUM) and shutil.which(CHROMEDRIVER)):
        pytest.fail("Debian's chromium and chromium-driver are needed (make test installs them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1200,800"):  # fmt: skip
        opts.add_argument(flag)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    yield driver
    driver.quit()


def _wait(cond, timeout: float = 60.0, what: str = ""):  # type: ignore[no-untyped-def]
    deadline = time.time() + timeout
    while time.time() < deadline:
        value = cond()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _click_segment(driver, info: dict, k: int) -> None:  # type: ignore[no-untyped-def]
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    canvas = driver.find_element(By.ID, "canvas")
    scale = canvas.size["width"] / info["width"]
    x, y, w, h = info["segments"][k]
    dx = (x + w / 2) * scale - canvas.size["width"] / 2
    dy = (y + h / 2) * scale - canvas.size["height"] / 2
    ActionChains(driver).move_to_element_with_offset(canvas, int(dx), int(dy)).click().perform()


def _shot(driver, name: str) -> None:  # type: ignore[no-untyped-def]
    if os.environ.get("LSP_SCREENSHOTS"):
        driver.save_screenshot(str(PROJECT_ROOT / "docs" / "images" / f"interactive_{name}.png"))


def test_training_mode_click_describe_reply_log_and_model(server, browser) -> None:  # type: ignore[no-untyped-def]
    from selenium.webdriver.common.by import By

    url, tmp = server
    before = httpx.get(f"{url}/api/status").json()
    browser.get(url)
    _wait(lambda: browser.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "0", what="scene 0")
    info = httpx.get(f"{url}/api/scenes/0").json()
    obj = _object_of(tmp, info, 1)
    _click_segment(browser, info, 1)
    prompt = browser.find_element(By.ID, "prompt")
    _wait(lambda: prompt.text == "Please describe what you are pointing at.", what="the prompt")
    said = f"there is a {obj['color']} {obj['type']} on the table"
    browser.find_element(By.ID, "text").send_keys(said)
    browser.find_element(By.ID, "send").click()
    reply = browser.find_element(By.ID, "reply")
    _wait(lambda: reply.text.startswith("Training my model"), what="the reply")
    assert reply.text == f"Training my model on the text, “{said}”"
    records = [json.loads(x) for x in (tmp / "log" / "interactions.jsonl").read_text().splitlines()]
    assert records[-1]["text"] == said and records[-1]["segment"] == 1
    after = _wait(lambda: (s := httpx.get(f"{url}/api/status").json())["version"] > before["version"] and s,
                  timeout=120, what="the model to learn")  # fmt: skip
    assert after["checksum"] != before["checksum"] and after["predicates"] > before["predicates"]
    _wait(lambda: "learned up to example" in browser.find_element(By.ID, "status").text, what="the status line")
    _shot(browser, "training")


def test_generation_mode_click_and_read_the_description(server, browser) -> None:  # type: ignore[no-untyped-def]
    from selenium.webdriver.common.by import By

    url, tmp = server
    _teach(url, tmp, 6)  # plain descriptions first, through the API
    browser.get(url)
    _wait(lambda: browser.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "0", what="scene 0")
    browser.find_element(By.ID, "mode-generate").click()
    info = httpx.get(f"{url}/api/scenes/0").json()
    _click_segment(browser, info, 1)
    reply = browser.find_element(By.ID, "reply")
    text = _wait(lambda: reply.text, timeout=60, what="a description")
    expected = httpx.post(f"{url}/api/describe", json={"scene": 0, "segment": 1}).json()
    assert expected["text"] and text == expected["text"]  # a description, not the "I do not know" answer
    _shot(browser, "generation")


def test_find_mode_lights_the_referent_asks_which_one_and_learns_the_answer(browser, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    from selenium.webdriver.common.by import By

    port = _free_port()
    proc = start_server(tmp_path, port, "find_margin=1000")  # every other candidate counts as close: it asks
    url = f"http://127.0.0.1:{port}"
    try:
        _teach(url, tmp_path, 3)
        browser.get(url)
        _wait(lambda: browser.find_element(By.TAG_NAME, "body").get_attribute("data-ready") == "0", what="scene 0")
        browser.find_element(By.ID, "mode-find").click()
        info = httpx.get(f"{url}/api/scenes/0").json()
        obj = _object_of(tmp_path, info, 1)
        text = f"the {obj['color']} {obj['type']}"
        browser.find_element(By.ID, "find-text").send_keys(text)
        browser.find_element(By.ID, "find").click()
        body = browser.find_element(By.TAG_NAME, "body")
        _wait(lambda: body.get_attribute("data-found") is not None, what="the answer")
        expected = httpx.post(f"{url}/api/find", json={"scene": 0, "text": text}).json()
        assert body.get_attribute("data-found") == str(expected["segment"]) and expected["ambiguous"]
        assert browser.find_element(By.ID, "reply").text == expected["reply"] and "which one" in expected["reply"]
        assert "λx" in browser.find_element(By.ID, "reading").text
        _shot(browser, "find")
        other = next(k for k in expected["near"] if k != expected["segment"])
        _click_segment(browser, info, other)  # the person points at the one meant
        _wait(lambda: body.get_attribute("data-clarified"), what="the answer to be sent")
        assert browser.find_element(By.ID, "reply").text.startswith("Thank you: that one. Training my model")
        records = [json.loads(x) for x in (tmp_path / "log" / "interactions.jsonl").read_text().splitlines()]
        assert (records[-1]["text"], records[-1]["segment"]) == (text, other)
    finally:
        proc.kill()
        proc.wait()


def _teach(url: str, tmp: Path, scenes: int) -> None:
    """Through the API, "the <colour> <type>" of every segment of the first scenes; wait until it is learned."""
    for index in range(scenes):
        info = httpx.get(f"{url}/api/scenes/{index}").json()
        for k in range(len(info["segments"])):
            obj = _object_of(tmp, info, k)
            r = httpx.post(f"{url}/api/train", json={"scene": index, "segment": k,
                                                      "text": f"the {obj['color']} {obj['type']}"})  # fmt: skip
            assert r.status_code == 200
    _wait(lambda: httpx.get(f"{url}/api/status").json()["pending"] == 0, timeout=300, what="learning")


def _object_of(tmp: Path, info: dict, k: int) -> dict:
    """The generator's object under segment ``k`` (to say true things in the tests)."""
    scenes = json.loads(next((tmp / "cache" / "synthetic").glob("*/scenes.json")).read_text())["scenes"]
    return max(scenes[info["id"]]["objects"], key=lambda o: _iou(o["bbox"], info["segments"][k]))


def _iou(a: list, b: list) -> float:
    ix = max(0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    iy = max(0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    return ix * iy / (a[2] * a[3] + b[2] * b[3] - ix * iy)


def test_kill_9_during_updates_loses_no_logged_example(tmp_path: Path) -> None:
    port = _free_port()
    proc = start_server(tmp_path, port, "online.steps=6")
    url = f"http://127.0.0.1:{port}"
    acknowledged: list[int] = []
    stop = threading.Event()

    def teach() -> None:
        k = 0
        while not stop.is_set():
            try:
                r = httpx.post(f"{url}/api/train", json={"scene": k % 6, "segment": 0, "text": f"the mug {k}"},
                               timeout=5)  # fmt: skip
                if r.status_code == 200:
                    acknowledged.append(r.json()["seq"])
            except httpx.HTTPError:
                return
            k += 1

    worker = threading.Thread(target=teach)
    worker.start()
    _wait(lambda: httpx.get(f"{url}/api/status").json()["version"] >= 2, timeout=120, what="updates")
    os.kill(proc.pid, signal.SIGKILL)  # while the learner is busy and posts keep coming
    proc.wait()
    stop.set()
    worker.join()
    lines = (tmp_path / "log" / "interactions.jsonl").read_bytes().split(b"\n")
    records = [json.loads(x) for x in lines if x.strip()]  # every line on disk is a whole record
    assert {r["seq"] for r in records} >= set(acknowledged) and len(acknowledged) >= 2
    proc = start_server(tmp_path, port)
    try:
        status = _wait(lambda: (s := httpx.get(f"{url}/api/status").json())["pending"] == 0 and s, timeout=300,
                       what="the restarted learner to catch up")  # fmt: skip
        assert status["logged"] == len(records) and status["learned"] == max(r["seq"] for r in records)
        assert not status["errors"]
    finally:
        proc.kill()
        proc.wait()
