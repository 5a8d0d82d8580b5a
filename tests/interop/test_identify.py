"""A `.tlog` recorded by MAVProxy during `rovpilot experiment` is accepted by
`rovpilot identify`: the experiment runs in real time on equation 18 (the
`tf` SITL plant) while MAVProxy listens and logs, and the transfer function
identified from MAVProxy's log lands near the true one. MAVProxy's endpoint says
`,board=forward`, so the daemon forwards the board's
own frames (its SCALED_IMU and its report of the pulses applied), so
MAVProxy's log has input and output on the board's clock, like the daemon's
own log: the identified poles and gain land within a few percent of eq 18."""
import json
import socket
import subprocess
import sys
import time
from pathlib import Path

from conftest import BIN, Daemon


def test_mavproxy_tlog_identifies_the_plant(tmp_path):
    d = Daemon(tmp_path, extra=["--plant", "tf", "--gyro-noise", "0"], udp_opts=",board=forward")
    exe = Path(sys.executable).parent / "mavproxy.py"
    log = tmp_path / "mavproxy.tlog"
    mp = subprocess.Popen(
        [sys.executable, str(exe), f"--master=udpin:127.0.0.1:{d.gcs_port}",
         f"--state-basedir={tmp_path}", f"--logfile={log}", "--default-modules=",
         "--non-interactive"],
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT,
        cwd=tmp_path)
    try:
        time.sleep(3)
        out = subprocess.run(
            [BIN, "experiment", "--connect", f"tcp:127.0.0.1:{d.tcp_port}", "--signal",
             "prbs", "--period", "1", "--amplitude", "60", "--duration", "30", "--arm"],
            capture_output=True, text=True, timeout=60, cwd=tmp_path)
        assert out.returncode == 0, out.stderr
        time.sleep(1)
    finally:
        mp.terminate()
        mp.wait(10)
        d.stop()
    assert log.exists() and log.stat().st_size > 100_000, "MAVProxy wrote no log"
    out = subprocess.run([BIN, "identify", str(log), "--model", "tf", "--json"],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    poles = sorted(p[0] for p in r["poles"])
    # Equation 18: poles -1.8106 and -0.2694, DC gain 0.02978 rad/PWM.
    for got, want in zip(poles, [-1.8106, -0.2694]):
        assert abs(got - want) <= 0.10 * abs(want), (poles, r)
    assert abs(r["dc_gain"] - 0.02978) <= 0.03 * 0.02978, r
    assert r["fit_pct"] > 95, r
