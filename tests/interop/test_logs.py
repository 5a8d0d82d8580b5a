"""Log download with real ground stations against `rovpilot run --sitl --log logs`:
MAVProxy's `log` module (`log list`, `log download N FILE`) and MAVSDK's LogFiles
plugin each list the folder and download logs byte for byte, the file being
written as a prefix of itself; TIMESYNC is answered (pymavlink)."""
import random
import re
import threading
import time

import pytest

from conftest import Daemon
from test_mavproxy import MavProxy
from test_pymavlink import connect as pymavlink_connect

# Oldest first: ids 1 and 2, then the daemon's own recording as 3. The
# second is a multiple of 90 bytes (no short last chunk ends it).
PREMADE = {
    "rovpilot-20240101-120000.tlog": 20_003,
    "rovpilot-20240102-120000.tlog": 9_000,
}


def make_logs(tmp_path):
    logs = tmp_path / "logs"
    logs.mkdir()
    rng = random.Random(24)
    files = {}
    for name, size in PREMADE.items():
        data = rng.randbytes(size)
        (logs / name).write_bytes(data)
        files[name] = data
    return logs, files


def current_log(logs):
    (path,) = [p for p in logs.glob("*.tlog") if p.name not in PREMADE]
    return path


def test_mavproxy_lists_and_downloads_logs(tmp_path):
    logs, files = make_logs(tmp_path)
    d = Daemon(tmp_path, extra=["--log", "logs"])
    mp = MavProxy(d.gcs_port, tmp_path, modules="log")
    try:
        mp.expect(r"Detected vehicle 1:1")
        mp.cmd("log list")
        m = mp.expect(r"Log 3\s+numLogs 3 lastLog 3 size (\d+)")
        current_size = int(m.group(1))
        listed = "\n".join(mp.seen[-5:])
        assert re.search(r"Log 1\s+numLogs 3 lastLog 3 size 20003 ", listed), listed
        assert re.search(r"Log 2\s+numLogs 3 lastLog 3 size 9000 ", listed), listed
        for log_id, name in enumerate(PREMADE, start=1):
            out = tmp_path / f"mavproxy-{log_id}.bin"
            mp.cmd(f"log download {log_id} {out}")
            m = mp.expect(rf"Finished downloading {re.escape(str(out))} \((\d+) bytes "
                          r"([0-9.]+) seconds, ([0-9.]+) kbyte/sec (\d+) retries\)", timeout=30)
            print(f"MAVProxy: log {log_id}: {m.group(1)} bytes in {m.group(2)} s, "
                  f"{m.group(3)} kB/s, {m.group(4)} retries")
            assert out.read_bytes() == files[name], f"log {log_id} differs"
        # The file being written, as listed: a prefix of it.
        out = tmp_path / "mavproxy-3.bin"
        mp.cmd(f"log download 3 {out}")
        mp.expect(rf"Finished downloading {re.escape(str(out))} \({current_size} bytes", timeout=30)
        got = out.read_bytes()
        assert current_log(logs).read_bytes()[:len(got)] == got
    finally:
        mp.close()
        d.stop()


def test_mavsdk_log_files_downloads_logs(tmp_path):
    mavsdk = pytest.importorskip("mavsdk")  # noqa: F841
    from mavsdk.plugins.log_files import LogFiles, LogFilesResult
    from test_mavsdk import connect as mavsdk_connect

    logs, files = make_logs(tmp_path)
    d = Daemon(tmp_path, extra=["--log", "logs"])
    sdk, system = mavsdk_connect(d)
    try:
        lf = LogFiles(system)
        entries = lf.get_entries()
        assert [e.id for e in entries] == [1, 2, 3]
        assert [e.size_bytes for e in entries[:2]] == list(PREMADE.values())
        assert entries[0].date == "2024-01-01T12:00:00Z"
        for e in entries:
            path = tmp_path / f"mavsdk-{e.id}.tlog"
            done, results = threading.Event(), []

            def on_progress(result, _progress, _user):
                if result != LogFilesResult.NEXT:
                    results.append(result)
                    done.set()

            t0 = time.time()
            lf.download_log_file_async(e, str(path), on_progress)
            assert done.wait(30), f"log {e.id}: no end of download"
            took = time.time() - t0
            assert results == [LogFilesResult.SUCCESS], results
            got = path.read_bytes()
            print(f"MAVSDK: log {e.id}: {len(got)} bytes in {took:.2f} s, "
                  f"{len(got) / took / 1000:.1f} kB/s")
            if e.id <= len(PREMADE):
                assert got == files[list(PREMADE)[e.id - 1]], f"log {e.id} differs"
            else:
                assert len(got) == e.size_bytes
                assert current_log(logs).read_bytes()[:len(got)] == got
    finally:
        del system
        sdk.destroy()
        d.stop()


def test_timesync_is_answered(daemon):
    m = pymavlink_connect(daemon)
    for ts1 in (1_234_567_890_123, 42):
        m.mav.timesync_send(0, ts1)
        t0 = time.time()
        reply = m.recv_match(type="TIMESYNC", condition=f"TIMESYNC.ts1=={ts1}",
                             blocking=True, timeout=3)
        assert reply is not None, "no TIMESYNC answer"
        assert reply.get_srcSystem() == 1 and reply.get_srcComponent() == 1
        assert reply.tc1 != 0
        print(f"TIMESYNC: tc1 {reply.tc1} ns, round trip {(time.time() - t0) * 1000:.1f} ms")
    # The vehicle's clock in ns: it moves on by about the time between requests.
    m.mav.timesync_send(0, 7)
    first = m.recv_match(type="TIMESYNC", condition="TIMESYNC.ts1==7", blocking=True, timeout=3)
    time.sleep(0.5)
    m.mav.timesync_send(0, 8)
    second = m.recv_match(type="TIMESYNC", condition="TIMESYNC.ts1==8", blocking=True, timeout=3)
    step_s = (second.tc1 - first.tc1) / 1e9
    assert 0.4 < step_s < 1.5, step_s
    # An answer (tc1 set) is not answered.
    m.mav.timesync_send(5, 9)
    assert m.recv_match(type="TIMESYNC", condition="TIMESYNC.ts1==9", blocking=True,
                        timeout=1) is None
