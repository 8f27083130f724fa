"""Drive MAVProxy (the PyPI package, headless) like a user at its prompt: commands on stdin, its
console read back; every wait bounded.

The console is read line by line on a thread: a select() on the pipe beside a buffered
readline() loses the lines already sitting in the buffer."""

from __future__ import annotations

import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

MAVPROXY = shutil.which("mavproxy.py", path=str(Path(sys.executable).parent))


class MavProxy:
    def __init__(self, port: int, target_system: int | None, cwd: Path) -> None:
        assert MAVPROXY, "MAVProxy comes with the interop extra (deploy/test.sh installs it)"
        target = [] if target_system is None else [f"--target-system={target_system}"]
        self.proc = subprocess.Popen([sys.executable, MAVPROXY, f"--master=udpin:127.0.0.1:{port}", *target,
                                      "--cmd=set heartbeat 0;"], cwd=cwd,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            with self._lock:
                self.lines.append(line.rstrip("\n"))

    @property
    def text(self) -> str:
        with self._lock:
            return "\n".join(self.lines)

    def mark(self) -> int:
        with self._lock:
            return len(self.lines)

    def since(self, mark: int) -> str:
        with self._lock:
            return "\n".join(self.lines[mark:])

    def send(self, command: str) -> int:
        """Type a command; returns the output mark before it (for ``wait`` / ``since``)."""
        m = self.mark()
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        return m

    def wait(self, text: str, timeout_s: float = 20.0, mark: int = 0) -> bool:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if text in self.since(mark):
                return True
            if self.proc.poll() is not None:
                return False
            time.sleep(0.1)
        return text in self.since(mark)

    def close(self) -> str:
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        self.proc.terminate()
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self._reader.join(timeout=5)
        return self.text
