"""Fixtures for the interop tests: a real `rovpilot run --sitl` on loopback,
restartable, with its own parameter file and ports."""
import contextlib
import os
import socket
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("ROVPILOT_BIN", str(ROOT / "target" / "debug" / "rovpilot"))


def isolated_env(workdir: Path) -> dict:
    """The environment for a daemon in workdir, its state folders there too
    (no test touches the user's own config, parameters or logs)."""
    return {**os.environ, "XDG_DATA_HOME": str(workdir / "xdg-data"),
            "XDG_CONFIG_HOME": str(workdir / "xdg-config")}


def free_port(kind=socket.SOCK_DGRAM):
    with socket.socket(socket.AF_INET, kind) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Daemon:
    """`rovpilot run --sitl` sending to a client's UDP port, with a TCP server too."""

    def __init__(self, workdir: Path, extra=(), udp_opts="", tcp_opts=""):
        self.dir = workdir
        self.udp_opts, self.tcp_opts = udp_opts, tcp_opts
        self.gcs_port = free_port()
        self.tcp_port = free_port(socket.SOCK_STREAM)
        self.params = workdir / "params" / "rovpilot.parm"
        self.extra = list(extra)
        self.proc = None
        self.start()

    def start(self):
        args = [BIN, "run", "--sitl",
                "--gcs", f"udpout:127.0.0.1:{self.gcs_port}{self.udp_opts}",
                "--gcs", f"tcpin:127.0.0.1:{self.tcp_port}{self.tcp_opts}",
                "--params", str(self.params), *self.extra]
        self.log = open(self.dir / "daemon.log", "a")
        self.proc = subprocess.Popen(args, cwd=self.dir, stdout=self.log, stderr=self.log,
                                     env=isolated_env(self.dir))
        time.sleep(0.3)
        assert self.proc.poll() is None, (self.dir / "daemon.log").read_text()

    def stop(self):
        if self.proc and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.log.close()

    def restart(self):
        self.stop()
        self.start()


@contextlib.contextmanager
def sitl_and_daemon(tmp_path, transport="pty", sitl_extra=()):
    """`rovpilot sitl` as its own process (pty or UDP) and `rovpilot run` on
    the other end; yields the UDP port the daemon sends ground-station traffic to."""
    gcs = free_port()
    if transport == "pty":
        link = tmp_path / "board-tty"
        sitl_args, board = ["--link", f"pty:{link}"], f"serial:{link}:115200"
    else:
        port = free_port()
        sitl_args, board = ["--link", f"udpout:127.0.0.1:{port}"], f"udpin:127.0.0.1:{port}"
    log = open(tmp_path / "procs.log", "w")
    sitl = subprocess.Popen([BIN, "sitl", *sitl_args, *sitl_extra], stdout=log, stderr=log,
                            cwd=tmp_path)
    if transport == "pty":
        end = time.time() + 10
        while not link.exists() and time.time() < end:
            time.sleep(0.05)
    daemon = subprocess.Popen(
        [BIN, "run", "--board", board, "--gcs", f"udpout:127.0.0.1:{gcs}",
         "--params", str(tmp_path / "p.parm")], stdout=log, stderr=log, cwd=tmp_path,
        env=isolated_env(tmp_path))
    try:
        yield gcs
    finally:
        for p in (daemon, sitl):
            p.terminate()
            try:
                p.wait(5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        log.close()


@pytest.fixture
def daemon(tmp_path):
    d = Daemon(tmp_path)
    yield d
    d.stop()
