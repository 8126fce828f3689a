"""`covillm console`: its help, bad input in one line, and the token of a non-loopback bind."""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

COVILLM = [sys.executable, "-c", "from covillm.cli import main; main()"]
ENV = {**os.environ, "MUJOCO_GL": "egl", "COLUMNS": "200", "PYTHONUNBUFFERED": "1"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_help_names_the_safety_rules() -> None:
    p = subprocess.run([*COVILLM, "console", "--help"], capture_output=True, text=True,
                       env=ENV, timeout=60, check=False)
    assert p.returncode == 0
    assert "E-STOP" in p.stdout and "127.0.0.1" in p.stdout and "token" in p.stdout


def test_twin_and_config_together_is_one_line(tmp_path: Path) -> None:
    p = subprocess.run([*COVILLM, "console", "--twin", "--config", "cell.toml"],
                       capture_output=True, text=True, env=ENV, timeout=60, check=False,
                       cwd=tmp_path)
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "not both" in p.stderr


def _get(url: str, token: str | None = None) -> int:
    req = urllib.request.Request(url, headers={"X-CoViLLM-Token": token} if token else {})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return int(r.status)
    except urllib.error.HTTPError as exc:
        return int(exc.code)
    except urllib.error.URLError:  # not listening yet
        return 0


def test_any_other_bind_prints_a_token_and_refuses_requests_without_it(tmp_path: Path) -> None:
    port = _free_port()
    proc = subprocess.Popen(
        [*COVILLM, "console", "--host", "0.0.0.0", "--port", str(port), "--runs", "runs"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=ENV, cwd=tmp_path,
    )
    try:
        token = None
        t_end = time.monotonic() + 90
        assert proc.stdout is not None
        while token is None and time.monotonic() < t_end:
            line = proc.stdout.readline()
            m = re.match(r"token: (\S+)", line.strip())
            token = m.group(1) if m else None
        assert token and len(token) >= 20
        url = f"http://127.0.0.1:{port}/api/state"
        while _get(url, token) != 200:
            assert time.monotonic() < t_end and proc.poll() is None
            time.sleep(0.2)
        assert _get(url) == 403
        assert _get(url, "wrong") == 403
        assert _get(f"http://127.0.0.1:{port}/?token={token}") == 200
    finally:
        proc.terminate()
        proc.wait(20)
