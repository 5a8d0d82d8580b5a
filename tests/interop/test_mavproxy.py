"""MAVProxy (the console ground station) against `rovpilot run --sitl`,
driven through its command line as a user types."""
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path


class MavProxy:
    def __init__(self, port, workdir, modules="param,arm,mode,ftp,rc,cmdlong"):
        exe = Path(sys.executable).parent / "mavproxy.py"
        mods = [f"--default-modules={modules}"] if modules else []
        self.proc = subprocess.Popen(
            [sys.executable, str(exe), f"--master=udpin:127.0.0.1:{port}",
             f"--state-basedir={workdir}", *mods],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
            text=True, bufsize=1, cwd=workdir)
        self.lines = queue.Queue()
        self.seen = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self):
        for line in self.proc.stdout:
            self.lines.put(line.rstrip("\n"))

    def cmd(self, text):
        self.proc.stdin.write(text + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern, timeout=20):
        rx = re.compile(pattern)
        end = time.time() + timeout
        while time.time() < end:
            try:
                line = self.lines.get(timeout=0.2)
            except queue.Empty:
                continue
            self.seen.append(line)
            m = rx.search(line)
            if m:
                return m
        raise AssertionError(f"no /{pattern}/ in MAVProxy output:\n" + "\n".join(self.seen[-40:]))

    def expect_all(self, *patterns, timeout=20):
        """Waits until every pattern has appeared, in any order."""
        start = len(self.seen)
        end = time.time() + timeout
        todo = [re.compile(p) for p in patterns]
        while time.time() < end:
            todo = [rx for rx in todo if not any(rx.search(l) for l in self.seen[start:])]
            if not todo:
                return
            try:
                self.seen.append(self.lines.get(timeout=0.2))
            except queue.Empty:
                pass
        raise AssertionError(f"missing {[rx.pattern for rx in todo]} in MAVProxy output:\n"
                             + "\n".join(self.seen[-40:]))

    def close(self):
        try:
            self.cmd("exit")
            self.proc.wait(5)
        except Exception:
            self.proc.kill()
            self.proc.wait()


def param_value(mp, name):
    mp.cmd(f"param show {name}")
    return float(mp.expect(name + r"\s+(-?[0-9.eE+-]+)").group(1))


def test_mavproxy_session(daemon, tmp_path):
    mp = MavProxy(daemon.gcs_port, tmp_path)
    try:
        mp.expect(r"Detected vehicle 1:1")
        mp.expect(r"Mode MANUAL")
        # The FTP NAK sends MAVProxy straight to PARAM_REQUEST_LIST.
        t0 = time.time()
        n = int(mp.expect(r"Received (\d+) parameters").group(1))
        assert n >= 10
        assert time.time() - t0 < 8, "parameter download waited for an FTP timeout"
        assert abs(param_value(mp, "JS_GAIN_DEFAULT") - 0.5) < 1e-6
        mp.cmd("param set JS_GAIN_DEFAULT 0.7")
        time.sleep(1.0)
        assert abs(param_value(mp, "JS_GAIN_DEFAULT") - 0.7) < 1e-6
        # Disarmed and without a fix yet is fine; a mode rovpilot does not fly is not.
        mp.cmd("mode POSHOLD")
        mp.expect(r"DO_SET_MODE: DENIED")
    finally:
        mp.close()

    daemon.restart()
    mp = MavProxy(daemon.gcs_port, tmp_path)
    try:
        mp.expect(r"Received (\d+) parameters")
        assert abs(param_value(mp, "JS_GAIN_DEFAULT") - 0.7) < 1e-6
        mp.cmd("arm throttle")
        mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED")
        mp.cmd("status VFR_HUD")
        start = int(mp.expect(r"VFR_HUD \{.*heading : (\d+)").group(1))
        # MAVProxy's `rc` sends RC_CHANNELS_OVERRIDE; channel 4 is yaw, as in ArduSub.
        mp.cmd("rc 4 1800")
        time.sleep(3.0)
        mp.cmd("status VFR_HUD")
        now = int(mp.expect(r"VFR_HUD \{.*heading : (\d+)").group(1))
        turned = (now - start) % 360
        assert 10 <= turned <= 180, f"heading went from {start} to {now}"
        mp.cmd("rc 4 1500")
        # Mode switching by name, as a MAVProxy user does it.
        for mode in ("STABILIZE", "GUIDED", "MANUAL"):
            mp.cmd(f"mode {mode}")
            mp.expect_all(r"DO_SET_MODE: ACCEPTED", rf"Mode {mode}")
        # ACRO, the yaw-rate mode, by name too.
        mp.cmd("mode ACRO")
        mp.expect_all(r"DO_SET_MODE: ACCEPTED", r"Mode ACRO")
        mp.cmd("mode MANUAL")
        mp.expect_all(r"DO_SET_MODE: ACCEPTED", r"Mode MANUAL")
        mp.cmd("disarm")
        mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED")
    finally:
        mp.close()


def test_mavproxy_signing_module_sets_the_key_and_keeps_control(tmp_path):
    """The recipe of docs/signing.md: MAVProxy on a link marked trusted runs `signing
    setup PASSPHRASE`; rovpilot stores sha256(PASSPHRASE) as its key, signs
    what it sends, and from then on takes only signed frames from links that
    are not trusted."""
    import hashlib

    from conftest import Daemon
    from pymavlink import mavutil

    d = Daemon(tmp_path, udp_opts=",trusted")
    mp = MavProxy(d.gcs_port, tmp_path)
    try:
        mp.expect(r"Detected vehicle 1:1")
        mp.expect(r"Received (\d+) parameters")
        mp.cmd("module load signing")
        mp.expect(r"Loaded module signing")
        mp.cmd("signing setup rovpilot-passphrase")
        mp.expect(r"Signing key set")
        key_file = d.params.parent / "signing.key"
        end = time.time() + 5
        while time.time() < end and not key_file.exists():
            time.sleep(0.05)
        want = hashlib.sha256(b"rovpilot-passphrase").hexdigest()
        assert key_file.read_text().strip() == want
        # MAVProxy, now signing, still sets parameters.
        mp.cmd("param set YAW_KP 275")
        time.sleep(1.0)
        assert abs(param_value(mp, "YAW_KP") - 275) < 1e-3
        # A ground station without the key on the (untrusted) TCP link is ignored.
        m = mavutil.mavlink_connection(f"tcp:127.0.0.1:{d.tcp_port}", source_system=250)
        m.mav.heartbeat_send(6, 8, 0, 0, 0)
        for _ in range(3):
            m.mav.param_set_send(1, 1, b"YAW_KP", 111.0, 9)
            time.sleep(0.2)
        m.close()
        time.sleep(0.5)
        assert abs(param_value(mp, "YAW_KP") - 275) < 1e-3
    finally:
        mp.close()
        d.stop()


def test_mavproxy_default_modules_announce_no_fence_breach(daemon, tmp_path):
    """With MAVProxy's default modules (fence and battery among them), a
    vehicle without a fence must not be announced as breaching one: the fence
    module reads SYS_STATUS's GEOFENCE health bit."""
    mp = MavProxy(daemon.gcs_port, tmp_path, modules=None)
    try:
        mp.expect(r"Detected vehicle 1:1")
        mp.expect(r"Received (\d+) parameters", timeout=30)
        mp.cmd("status SYS_STATUS")
        mp.expect(r"SYS_STATUS \{")
        time.sleep(3.0)
        mp.cmd("status GPS_RAW_INT")
        mp.expect(r"GPS_RAW_INT \{")
        while not mp.lines.empty():
            mp.seen.append(mp.lines.get())
        breach = [l for l in mp.seen if "fence breach" in l.lower()]
        assert not breach, "\n".join(mp.seen[-40:])
    finally:
        mp.close()


def test_mavproxy_link_shows_no_loss_idle_or_armed(daemon, tmp_path):
    """MAVProxy's `link` counts frames lost by sequence number: 0 on loopback,
    idle and armed (the vehicle keeps one sequence counter per link)."""
    mp = MavProxy(daemon.gcs_port, tmp_path, modules="link,arm,mode,rc")
    try:
        mp.expect(r"Detected vehicle 1:1")
        time.sleep(3)
        mp.cmd("link")
        m = mp.expect(r"link \S+ \S+ \((\d+) packets, .* (\d+) lost, ([0-9.]+)% loss")
        assert int(m.group(1)) > 50 and int(m.group(2)) == 0, m.group(0)
        mp.cmd("arm throttle")
        mp.expect(r"ARMED|Armed")
        for _ in range(6):
            mp.cmd("rc 4 1600")
            time.sleep(0.5)
        mp.cmd("link")
        m = mp.expect(r"link \S+ \S+ \((\d+) packets, .* (\d+) lost, ([0-9.]+)% loss")
        assert int(m.group(2)) == 0, m.group(0)
    finally:
        mp.close()


def test_mavproxy_watches_the_turbidity(daemon, tmp_path):
    """MAVProxy's own `watch` prints the vehicle's turbidity as it comes."""
    mp = MavProxy(daemon.gcs_port, tmp_path)
    try:
        mp.expect(r"Detected vehicle 1:1")
        mp.cmd("watch NAMED_VALUE_FLOAT")
        mp.expect(r"NAMED_VALUE_FLOAT.*TURB_NTU", timeout=10)
        mp.expect(r"NAMED_VALUE_FLOAT.*TURB_V\b", timeout=10)
    finally:
        mp.close()
