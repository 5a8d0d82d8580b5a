"""rovpilot's page in a real browser: headless Chromium driven through
chromedriver (selenium) against `rovpilot run --sitl --web 127.0.0.1:PORT`
on a port of its own, with real clients beside it. The page loads with no
console error; its heading plot follows a yaw a pymavlink pilot makes; a gain
edited on the page reaches pymavlink as PARAM_VALUE and survives a restart;
arming from the page is seen by MAVProxy; refusals show the vehicle's reason.
`test_screenshots_of_each_view` writes web-*.png (1280x800) into a temporary
folder, or into ROVPILOT_SHOTS_DIR when it is set (`ROVPILOT_SHOTS_DIR=docs/figures`
refreshes the figures of docs/web.md), so a test run leaves the checkout as it was.

Needs Debian's `chromium` and `chromedriver` (skipped without them)."""
import base64
import os
import shutil
import tempfile
import socket
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from conftest import ROOT, Daemon, free_port
from test_mavproxy import MavProxy
from test_pymavlink import wait_vehicle_heartbeat

webdriver = pytest.importorskip("selenium.webdriver")
from selenium.webdriver.chrome.service import Service  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402
from selenium.webdriver.common.keys import Keys  # noqa: E402

M = mavutil.mavlink
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = shutil.which("chromedriver") or "/usr/bin/chromedriver"
FIGURES = Path(os.environ.get("ROVPILOT_SHOTS_DIR") or tempfile.mkdtemp(prefix="rovpilot-shots-"))
if not FIGURES.is_absolute():
    FIGURES = ROOT / FIGURES
WIDTH, HEIGHT = 1280, 800

pytestmark = pytest.mark.skipif(
    not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()),
    reason="needs chromium and chromedriver (Debian packages)")


def chromium(window, logs, extra=()):
    """Headless Chromium through chromedriver: `window` "W,H", the log
    types to keep, more flags."""
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
              f"--window-size={window}", *extra):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {t: "ALL" for t in logs})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def wait_port(port, timeout=10):
    end = time.time() + timeout
    while time.time() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        time.sleep(0.05)
    raise AssertionError(f"nothing listens on {port}")


def web_daemon(tmp_path, log=True):
    port = free_port(socket.SOCK_STREAM)
    extra = ["--web", f"127.0.0.1:{port}",
             "--log", str(tmp_path / "logs") if log else "off"]
    (tmp_path / "params").mkdir(exist_ok=True)
    d = Daemon(tmp_path, extra=extra)
    d.web_port = port
    wait_port(port)
    return d


@pytest.fixture
def daemon(tmp_path):
    d = web_daemon(tmp_path)
    yield d
    d.stop()


class Page:
    """The browser on the daemon's page."""

    def __init__(self, port):
        self.d = chromium(f"{WIDTH},{HEIGHT}", ["browser"])
        # The viewport itself 1280x800, whatever the window's frame takes.
        self.d.execute_cdp_cmd("Emulation.setDeviceMetricsOverride", {
            "width": WIDTH, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False})
        self.url = f"http://127.0.0.1:{port}/"
        self.console = []

    def open(self, view="live"):
        if self.d.current_url.startswith(self.url):
            self.d.execute_script(f"location.hash = '#{view}'")
        else:
            self.d.get(f"{self.url}#{view}")
        self.until(lambda: self.d.execute_script("return document.body.dataset.view") == view)

    def el(self, id_):
        return self.d.find_element(By.ID, id_)

    def attr(self, id_, name):
        return self.el(id_).get_attribute(name)

    def until(self, pred, timeout=15, what=None):
        end = time.time() + timeout
        while time.time() < end:
            try:
                v = pred()
            except Exception:  # an element not there yet
                v = None
            if v:
                return v
            time.sleep(0.1)
        raise AssertionError(f"timed out waiting for {what or pred}")

    def connected(self, timeout=15):
        self.until(lambda: self.attr("conn", "data-state") == "vehicle", timeout, "the vehicle")

    def logs(self):
        """The browser's console since the last call."""
        new = self.d.get_log("browser")
        self.console += new
        return new

    def errors(self, allowed=()):
        return [e for e in self.logs() if e["level"] == "SEVERE"
                and not any(a in e["message"] for a in allowed)]

    def type_into(self, el, text):
        el.click()
        el.send_keys(Keys.CONTROL, "a")
        el.send_keys(text)

    def shoot(self, name, max_height=1400):
        """FIGURES/web-NAME.png: the page at 1280 wide, as tall as its
        content (at most `max_height`), the viewport 1280x800 around it."""
        h = min(max_height, self.d.execute_script("return document.documentElement.scrollHeight"))
        shot = self.d.execute_cdp_cmd("Page.captureScreenshot", {
            "format": "png", "captureBeyondViewport": True,
            "clip": {"x": 0, "y": 0, "width": WIDTH, "height": max(h, HEIGHT), "scale": 1}})
        FIGURES.mkdir(parents=True, exist_ok=True)
        (FIGURES / f"web-{name}.png").write_bytes(base64.b64decode(shot["data"]))

    def close(self):
        self.d.quit()


@pytest.fixture
def page(daemon):
    p = Page(daemon.web_port)
    yield p
    p.close()


class Pilot:
    """A pymavlink ground station on the daemon's TCP server that flies as
    a gamepad does: HEARTBEAT at 1 Hz and MANUAL_CONTROL at 20 Hz from a
    thread, the yaw stick in `r` (-1000..1000)."""

    def __init__(self, daemon, url=None):
        url = url or f"tcp:127.0.0.1:{daemon.tcp_port}"
        self.m = mavutil.mavlink_connection(url, source_system=255, source_component=191)
        self.r = 0
        self.lock = threading.Lock()
        self.running = True
        wait_vehicle_heartbeat(self.m)
        self.thread = threading.Thread(target=self._fly, daemon=True)
        self.thread.start()

    def _fly(self):
        n = 0
        while self.running:
            with self.lock:
                if n % 20 == 0:
                    self.m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                self.m.mav.manual_control_send(1, 0, 0, 500, self.r, 0)
            n += 1
            time.sleep(0.05)

    def command(self, cmd, *params):
        p = list(params) + [0] * (7 - len(params))
        with self.lock:
            self.m.mav.command_long_send(1, 1, cmd, 0, *p)
        end = time.time() + 3
        while time.time() < end:
            ack = self.m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.5)
            if ack and ack.command == cmd:
                return ack.result
        raise AssertionError(f"no COMMAND_ACK for {cmd}")

    def arm(self, mode=19):
        end = time.time() + 10
        while self.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != M.MAV_RESULT_ACCEPTED:
            assert time.time() < end, "never armed"
            time.sleep(0.2)
        assert self.command(M.MAV_CMD_DO_SET_MODE, 1, mode) == M.MAV_RESULT_ACCEPTED

    def param(self, name, timeout=5, request=True):
        """The next PARAM_VALUE of `name` (asked for with PARAM_REQUEST_READ
        unless `request` is false)."""
        if request:
            with self.lock:
                self.m.mav.param_request_read_send(1, 1, name.encode(), -1)
        end = time.time() + timeout
        while time.time() < end:
            p = self.m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
            if p and p.param_id == name:
                return p.param_value
        raise AssertionError(f"no PARAM_VALUE {name}")

    def close(self):
        self.running = False
        self.thread.join(2)
        self.m.close()


def heading(page):
    return float(page.attr("heading-plot", "data-heading-deg"))


def turned(a, b):
    """Degrees from heading a to b, -180..180."""
    return (b - a + 180) % 360 - 180


def test_the_page_loads_every_view_without_a_console_error(page):
    page.open("live")
    page.connected()
    # The vehicle's state, telemetry and the links' rates arrive.
    page.until(lambda: page.attr("armed", "data-armed") == "false", what="the armed state")
    page.until(lambda: page.el("mode").text == "MANUAL", what="the mode")
    page.until(lambda: int(page.attr("heading-plot", "data-samples")) >= 10, what="headings")
    page.until(lambda: page.el("voltage").text.endswith(" V"), what="the supply")
    page.until(lambda: page.el("turbidity").text.endswith(" NTU"), what="turbidity")
    page.until(lambda: "board" in page.el("links-table").text, what="the links")
    page.until(lambda: page.el("thrusters").text.count("1500") == 3, what="the thrusters")
    # The vehicle echoes the page's TIMESYNC: the round trip is shown.
    page.until(lambda: page.attr("rtt", "data-ms"), what="a TIMESYNC round trip")
    assert page.el("rtt").text.endswith(" ms")
    page.open("params")
    page.until(lambda: page.attr("param-count", "data-received") == page.attr("param-count", "data-count")
               and int(page.attr("param-count", "data-count")) > 100, what="the parameter list")
    page.open("gains")
    page.until(lambda: page.attr("gains-plot", "data-kp") == "260", what="the step response")
    page.open("logs")
    page.until(lambda: page.attr("log-heading", "data-log"), what="a log's plot")
    time.sleep(1.5)
    assert page.errors() == [], page.console
    # Everything the page sent, the daemon could read.
    assert page.d.execute_script("return document.readyState") == "complete"


def test_the_heading_plot_follows_a_pymavlink_yaw(daemon, page):
    page.open("live")
    page.connected()
    pilot = Pilot(daemon)
    try:
        pilot.arm(mode=0)  # STABILIZE: the stick is a yaw rate, released it holds
        page.until(lambda: page.attr("armed", "data-armed") == "true", what="ARMED on the page")
        page.until(lambda: page.attr("mode", "data-mode") == "STABILIZE")
        h0 = heading(page)
        n0 = int(page.attr("heading-plot", "data-samples"))
        pilot.r = 1000
        time.sleep(2.5)
        h1 = heading(page)
        assert turned(h0, h1) > 30, (h0, h1)
        pilot.r = 0
        # Released: the vehicle holds a heading and the page plots its setpoint.
        page.until(lambda: page.attr("heading-plot", "data-setpoint-deg"), what="a setpoint")
        # The hold settles on the setpoint the page shows.
        page.until(lambda: abs(turned(float(page.attr("heading-plot", "data-setpoint-deg")),
                                      heading(page))) < 3, 10, "the heading to settle")
        hold = heading(page)
        pilot.r = -1000
        time.sleep(2.5)
        h2 = heading(page)
        assert turned(hold, h2) < -30, (hold, h2)
        assert int(page.attr("heading-plot", "data-samples")) > n0 + 40
        pilot.r = 0
    finally:
        pilot.close()
    assert page.errors() == [], page.console


def test_a_gain_edited_on_the_page_reaches_pymavlink_and_survives_a_restart(daemon, page):
    page.open("gains")
    page.connected()
    page.until(lambda: page.el("kp").get_attribute("value") == "260", what="the vehicle's YAW_KP")
    page.until(lambda: page.attr("gains-plot", "data-kp") == "260")
    before = float(page.attr("gains-plot", "data-overshoot"))
    # Redrawn as it is typed, before anything is sent.
    page.type_into(page.el("kp"), "330")
    page.until(lambda: page.attr("gains-plot", "data-kp") == "330", what="the redrawn response")
    assert float(page.attr("gains-plot", "data-overshoot")) != before
    pilot = Pilot(daemon)
    try:
        assert pilot.param("YAW_KP") == 260
        page.el("gains-send").click()
        # The echo is broadcast: pymavlink hears it without asking.
        assert pilot.param("YAW_KP", request=False) == 330
        page.until(lambda: page.attr("gains-result", "data-state") == "saved", what="saved")
    finally:
        pilot.close()

    page.logs()
    daemon.restart()
    # The page reconnects by itself to the restarted daemon.
    page.until(lambda: page.attr("conn", "data-state") != "vehicle", 10, "the page to see the restart")
    page.connected(20)
    pilot = Pilot(daemon)
    try:
        assert pilot.param("YAW_KP") == 330
    finally:
        pilot.close()
    page.until(lambda: page.el("kp").get_attribute("value") == "330", what="330 back on the page")
    page.open("params")
    page.until(lambda: page.d.find_element(By.CSS_SELECTOR, "tr[data-name=YAW_KP]")
               .get_attribute("data-value") == "330")
    # While the daemon was down the socket and the status poll failed; nothing else.
    down = ("WebSocket connection to", "ERR_CONNECTION_REFUSED", "ERR_CONNECTION_RESET",
            "ERR_EMPTY_RESPONSE")
    assert page.errors(allowed=down) == [], page.console


def test_arming_from_the_page_is_seen_by_mavproxy(daemon, page, tmp_path):
    mp = MavProxy(daemon.gcs_port, tmp_path)
    try:
        mp.expect(r"Detected vehicle 1:1")
        page.open("live")
        page.connected()
        page.until(lambda: page.attr("armed", "data-armed") == "false")
        page.el("arm").click()
        page.until(lambda: page.attr("cmd-result", "data-result") == "MAV_RESULT_ACCEPTED", what="the ack")
        mp.expect(r"(?<!DIS)ARMED")
        page.until(lambda: page.attr("armed", "data-armed") == "true", what="ARMED on the page")
        page.el("disarm").click()
        mp.expect(r"DISARMED")
        page.until(lambda: page.attr("armed", "data-armed") == "false")
    finally:
        mp.close()
    assert page.errors() == [], page.console


def test_refusals_show_the_vehicles_reason_and_the_unchanged_value(page):
    page.open("live")
    page.connected()
    # A mode this vehicle cannot fly: DENIED, with ArduSub's reason.
    sel = page.el("mode-select")
    page.until(lambda: sel.find_elements(By.CSS_SELECTOR, "option[value='16']"))
    page.d.execute_script("arguments[0].value = '16'", sel)
    page.el("mode-set").click()
    page.until(lambda: page.attr("cmd-result", "data-result") == "MAV_RESULT_DENIED", what="DENIED")
    page.until(lambda: "POSHOLD requires position" in page.el("cmd-result").text, what="the reason")
    assert page.el("mode").text == "MANUAL"
    # A value out of range: the vehicle's STATUSTEXT and its value, unchanged.
    page.open("params")
    page.until(lambda: page.attr("param-count", "data-received") == page.attr("param-count", "data-count"))
    page.type_into(page.el("param-search"), "heading hold")
    row = page.d.find_element(By.CSS_SELECTOR, "tr[data-name=YAW_KP]")
    assert row.is_displayed()
    assert not page.d.find_element(By.CSS_SELECTOR, "tr[data-name=MOT_PWM_MIN]").is_displayed()
    box = row.find_element(By.TAG_NAME, "input")
    page.type_into(box, "5000")
    box.send_keys(Keys.ENTER)
    page.until(lambda: row.get_attribute("data-state") == "refused", what="refused")
    state = row.find_element(By.CLASS_NAME, "state").text
    assert "YAW_KP must be in 0..2000" in state and "still 260" in state, state
    assert box.get_attribute("value") == "260"
    assert row.get_attribute("data-value") == "260"
    assert page.errors() == [], page.console


def test_a_daemon_without_a_log_folder_says_so(tmp_path):
    d = web_daemon(tmp_path, log=False)
    p = Page(d.web_port)
    try:
        p.open("logs")
        p.until(lambda: p.attr("logs-none", "data-reason") == "no-dir", what="the notice")
        assert "--log off" in p.el("logs-none").text
        assert p.errors() == [], p.console
    finally:
        p.close()
        d.stop()


def test_screenshots_of_each_view(daemon, page):
    """FIGURES/web-{live,params,gains,logs}.png after a short flight."""
    # The pilot where QGroundControl would be, on the UDP port the daemon
    # sends to (nobody listening there shows as dropped frames).
    pilot = Pilot(daemon, f"udpin:127.0.0.1:{daemon.gcs_port}")
    page.open("live")
    page.connected()
    try:
        pilot.arm(mode=0)
        for r, s in ((0, 4), (1000, 2), (0, 5), (-1000, 1.2), (0, 5)):
            pilot.r = r
            time.sleep(s)
        page.until(lambda: page.attr("heading-plot", "data-setpoint-deg"), what="a held heading")
        page.until(lambda: page.el("messages").text, what="a message")
        time.sleep(1.0)
        page.shoot("live")

        page.open("params")
        page.until(lambda: page.attr("param-count", "data-received") == page.attr("param-count", "data-count"))
        page.type_into(page.el("param-search"), "YAW")
        row = page.d.find_element(By.CSS_SELECTOR, "tr[data-name=YAW_KP]")
        box = row.find_element(By.TAG_NAME, "input")
        page.type_into(box, "2600")
        box.send_keys(Keys.ENTER)
        page.until(lambda: row.get_attribute("data-state") == "refused")
        page.shoot("params", max_height=HEIGHT)

        page.open("gains")
        page.until(lambda: page.attr("gains-plot", "data-kp") == "260")
        page.type_into(page.el("kp"), "400")
        page.type_into(page.el("ki"), "40")
        page.until(lambda: page.attr("gains-plot", "data-ki") == "40")
        time.sleep(0.5)
        page.shoot("gains")

        page.open("logs")
        page.until(lambda: page.attr("log-heading", "data-log"))
        time.sleep(0.5)
        page.shoot("logs")
    finally:
        pilot.close()
    for v in ("live", "params", "gains", "logs"):
        assert (FIGURES / f"web-{v}.png").stat().st_size > 10_000
    assert page.errors() == [], page.console
