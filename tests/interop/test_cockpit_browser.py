"""The real Cockpit (Blue Robotics' browser ground station, the build in
../shared/cockpit/cockpit-dist.tar.xz) in headless Chromium with a fresh
profile, served from a port of its own, against `rovpilot run --sitl` with
that origin in --web-origins. Asserts what a pilot sees: the vehicle
connected, disarmed, in MANUAL; the default Submarine views imported (not
"You currently have no widgets"); the heading, depth, water temperature, pilot gain, lights and
camera tilt as numbers; arming from the page's slider, and the pilot-input
failsafe disarming each arming (a browser without a joystick sends no
MANUAL_CONTROL); and no request in a retry loop, counted from the
browser's network log.

The pilot gives Cockpit the vehicle's address (`127.0.0.1:PORT`), which it
keeps in localStorage `cockpit-vehicle-address`; everything else is found
from there, as on a BlueOS vehicle. `ROVPILOT_SHOTS_DIR=docs/figures`
refreshes docs/cockpit.md's screenshot. Needs Debian's chromium and
chromedriver (skipped without them)."""
import collections
import functools
import http.server
import json
import os
import shutil
import socket
import tarfile
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

import pytest

from conftest import ROOT, Daemon, free_port
from test_browser import CHROMEDRIVER, CHROMIUM, chromium, wait_port

webdriver = pytest.importorskip("selenium.webdriver")
from selenium.webdriver.common.action_chains import ActionChains  # noqa: E402
from selenium.webdriver.common.by import By  # noqa: E402

COCKPIT_TAR = Path(os.environ.get("ROVPILOT_COCKPIT_TAR")
                   or ROOT.parent / "shared" / "cockpit" / "cockpit-dist.tar.xz")
SHOTS = Path(os.environ.get("ROVPILOT_SHOTS_DIR") or tempfile.mkdtemp(prefix="rovpilot-shots-"))
if not SHOTS.is_absolute():
    SHOTS = ROOT / SHOTS

pytestmark = pytest.mark.skipif(
    not (Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()),
    reason="needs chromium and chromedriver (Debian packages)")

# BlueOS's status poll: Cockpit asks these once a second while the vehicle
# is online (src/stores/mainVehicle.ts), by design, not as a retry.
POLLED = {"/status", "/system-information/system/cpu",
          "/system-information/system/temperature", "/system-information/system/network"}


class Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def cockpit_site(tmp_path_factory):
    """Cockpit's files served over HTTP on a port of their own."""
    assert COCKPIT_TAR.exists(), f"no Cockpit build at {COCKPIT_TAR} (set ROVPILOT_COCKPIT_TAR)"
    root = tmp_path_factory.mktemp("cockpit")
    with tarfile.open(COCKPIT_TAR) as t:
        t.extractall(root, filter="data")
    port = free_port(socket.SOCK_STREAM)
    srv = http.server.ThreadingHTTPServer(
        ("127.0.0.1", port), functools.partial(Quiet, directory=str(root / "dist")))
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"http://127.0.0.1:{port}"
    srv.shutdown()


class Browser:
    """Headless Chromium with a fresh profile and its network log."""

    def __init__(self, profile):
        self.d = chromium("1600,900", ["performance"], (
            "--no-first-run", "--disable-background-networking", "--disable-component-update",
            "--disable-sync", "--disable-quic", f"--user-data-dir={profile}"))
        self.requests = {}  # requestId -> [wall time s, method, url, status]

    def network(self, host):
        """Reads the performance log: every request to `host`."""
        for e in self.d.get_log("performance"):
            m = json.loads(e["message"])["message"]
            p = m.get("params", {})
            if m["method"] == "Network.requestWillBeSent" and host in p["request"]["url"]:
                self.requests[p["requestId"]] = [e["timestamp"] / 1000,
                                                 p["request"]["method"], p["request"]["url"], None]
            elif m["method"] == "Network.responseReceived" and p["requestId"] in self.requests:
                self.requests[p["requestId"]][3] = p["response"]["status"]
        return list(self.requests.values())

    def text(self):
        return self.d.find_element(By.TAG_NAME, "body").text

    def until(self, what, cond, timeout=30):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                v = cond()
                if v:
                    return v
            except Exception:  # noqa: BLE001 - the page is still rendering
                pass
            time.sleep(0.25)
        self.d.save_screenshot(str(SHOTS / "cockpit-failed.png"))
        raise AssertionError(f"{what}: not within {timeout} s; page text: {self.text()[:600]!r}")

    def lake(self, name):
        return self.d.execute_script(
            "return window.cockpit && window.cockpit.getDataLakeVariableData(arguments[0])", name)

    def indicator(self, label):
        """The number a mini-widget shows above its label ("Pilot Gain")."""
        return self.d.execute_script("""
            for (const s of document.querySelectorAll('span')) {
              if (s.textContent.trim() === arguments[0]) {
                const mono = s.parentElement.querySelector('span.font-mono');
                if (mono) return mono.textContent.trim();
              }
            }
            return null;""", label)

    def arm_label(self):
        return self.d.execute_script("""
            for (const b of document.querySelectorAll('button span.unselectable')) {
              const t = b.textContent.trim();
              if (['Armed', 'Disarmed', '...', 'Offline'].includes(t)) return t;
            }
            return null;""")

    def arm_from_slider(self):
        """Clicks the arm button, then drags the slide-to-confirm handle."""
        self.d.execute_script("""
            for (const b of document.querySelectorAll('button span.unselectable')) {
              if (b.textContent.trim() === 'Disarmed') { b.closest('button').click(); return; }
            }""")
        handle = self.until("the slide-to-confirm", lambda: self.d.find_element(
            By.CSS_SELECTOR, "#slideunlock .slideunlock-handler"), 10)
        a = ActionChains(self.d)
        a.click_and_hold(handle)
        for _ in range(12):
            a.move_by_offset(40, 0)
        a.release().perform()

    def quit(self):
        self.d.quit()


def test_cockpit_flies_the_vehicle_with_its_default_submarine_views(tmp_path, cockpit_site):
    (tmp_path / "params").mkdir()
    web = free_port(socket.SOCK_STREAM)
    d = Daemon(tmp_path, extra=["--web", f"127.0.0.1:{web}", "--web-origins", cockpit_site,
                                "--log", "off"])
    wait_port(web)
    b = Browser(tmp_path / "profile")
    vehicle = f"127.0.0.1:{web}"
    try:
        # The pilot tells Cockpit where the vehicle is (its settings keep it
        # in localStorage), then opens it again.
        b.d.get(cockpit_site + "/")
        b.d.execute_script("localStorage.setItem('cockpit-vehicle-address', arguments[0]);", vehicle)
        b.d.get(cockpit_site + "/")
        opened = time.monotonic()

        assert b.until("connected and disarmed", lambda: b.arm_label() == "Disarmed", 40)
        assert b.until("the mode", lambda: b.d.execute_script(
            "const s = [...document.querySelectorAll('select')].find(s => [...s.options]"
            ".some(o => o.value === 'MANUAL')); return s && s.value") == "MANUAL")
        # The vehicle's default Submarine views, imported after the settings
        # store answered: its mini-widgets, not an empty view.
        assert b.until("the default views", lambda: b.indicator("Pilot Gain") is not None, 40)
        assert "You currently have no widgets" not in b.text()
        # ArduSub's indicators as numbers: JS_GAIN_DEFAULT 0.5, lights off,
        # the mount centred.
        assert b.until("the pilot gain", lambda: b.indicator("Pilot Gain") == "50.00"), \
            b.indicator("Pilot Gain")
        assert b.indicator("Lights (1)") == "0.000"
        assert b.indicator("Cam Tilt") == "50.00"
        # The heading: drawn on a canvas, read from Cockpit's data lake, and
        # the vehicle's own as the REST tree has it.
        b.until("the heading", lambda: b.lake("/mavlink/1/1/ATTITUDE/yaw") is not None)
        yaw = b.lake("/mavlink/1/1/ATTITUDE/yaw")
        with urllib.request.urlopen(
                f"http://{vehicle}/v1/mavlink/vehicles/1/components/1/messages/ATTITUDE/message/yaw") as r:
            assert abs(float(yaw) - json.loads(r.read())) < 0.05
        # Depth and the water's temperature from the depth sensor (AHRS2,
        # SCALED_PRESSURE2), floating at the surface in 15 degC water.
        b.until("the depth", lambda: b.lake("/mavlink/1/1/AHRS2/altitude") is not None)
        assert abs(float(b.lake("/mavlink/1/1/AHRS2/altitude"))) < 0.05
        b.until("the water temperature", lambda: b.indicator("Water Temp") not in (None, "--"))
        assert abs(float(b.indicator("Water Temp")) - 15.0) < 0.2, b.indicator("Water Temp")

        # Arming from the page's slider; no joystick, so no MANUAL_CONTROL,
        # and the pilot-input failsafe disarms each arming after 3 s.
        for n in (1, 2):
            b.arm_from_slider()
            try:
                b.until(f"armed ({n})", lambda: b.arm_label() == "Armed", 10)
            except AssertionError:
                # A drag the page did not take (seen once on a loaded
                # machine, with no command reaching the vehicle): the pilot
                # slides again.
                print(f"arming {n}: the slide did not take; sliding again")
                b.arm_from_slider()
                b.until(f"armed ({n})", lambda: b.arm_label() == "Armed", 10)
            armed_at = time.monotonic()
            b.until(f"disarmed by the failsafe ({n})", lambda: b.arm_label() == "Disarmed", 10)
            # (FS_PILOT_TIMEOUT 3 s after the arming; the page shows each
            # state up to a heartbeat late.)
            assert time.monotonic() - armed_at > 1.0
        # The screenshot without the fresh profile's welcome tour.
        b.d.execute_script("""
            for (const e of document.querySelectorAll('button')) {
              if (e.textContent.trim().toLowerCase() === "don't show again") e.click();
            }""")
        time.sleep(1)
        b.d.save_screenshot(str(SHOTS / "cockpit.png"))
        log = (tmp_path / "daemon.log").read_text()
        assert log.count("Pilot input lost: disarming") == 2, log

        # No retry loop: after the first sync, a quiet 15 s in which nothing
        # but BlueOS's 1 Hz status poll is asked more than twice, and no
        # answer is an error but the store's "not there" and the BlueOS
        # services rovpilot does not have (the file browser).
        quiet_from = time.time()
        time.sleep(15)
        reqs = b.network(vehicle)
        path = lambda url: url.split(vehicle, 1)[1].split("?")[0]  # noqa: E731
        late = collections.Counter((m, path(u)) for t, m, u, _ in reqs if t >= quiet_from)
        looping = {k: n for k, n in late.items() if n > 2 and k[1] not in POLLED}
        assert not looping, f"asked again and again: {looping}"
        for (m, p), n in late.items():
            if p in POLLED:
                assert n <= 18, f"{p} {n} times in 15 s"
        bad = [(m, path(u), s) for _, m, u, s in reqs
               if s is not None and s >= 400
               and not (s == 400 and "/bag/v1.0/get/" in u)
               and "/file-browser/" not in u]
        assert not bad, bad
        bags = sum(1 for _, _, u, _ in reqs if "/bag/v1.0/" in u)
        print(f"cockpit: {len(reqs)} requests to the vehicle in "
              f"{time.monotonic() - opened:.0f} s, {bags} to the settings store; "
              f"in the quiet 15 s: {sum(late.values())} ({dict(late)})")
        # The settings Cockpit keeps on the vehicle are in the daemon's data
        # folder, beside its parameters.
        bag = json.loads((tmp_path / "params" / "bag.json").read_text())
        assert "settings-v2" in bag["cockpit"], bag.keys()
    finally:
        b.quit()
        d.stop()
