"""The README's shell examples name files that exist and write only under the ignored runs/ (or
the swarm's logs/); the quick ones are run as written."""

import re
import shlex
import subprocess

import pytest

from conftest import ROOT, VENV_BIN

OUTPUT_FLAGS = {"--out", "--mcap", "--log-dir", "--param-file", "--state-dir"}
QUICK = [".venv/bin/usv-sim list", ".venv/bin/usv-sim params",
         ".venv/bin/usv-autopilot --config deploy/onboard/example.toml --check-config"]


def _commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    out = []
    for block in re.findall(r"```sh\n(.*?)```", text, re.S):
        for line in block.splitlines():
            cmd = re.split(r"\s#\s|\s{2,}#", line)[0].strip()
            if cmd:
                out.append(cmd)
    return out


def _words(cmd: str) -> list[tuple[str | None, str]]:
    """(the flag before it, word) for each word of cmd's simple commands (split at && and |)."""
    pairs = []
    for part in re.split(r"&&|\|(?![^\[]*\])", cmd):
        words = shlex.split(part.replace("[", " ").replace("]", " "))
        pairs += list(zip([None] + words[:-1], words))
    return pairs


def test_examples_name_only_files_that_exist_and_write_under_runs():
    cmds = _commands()
    assert len(cmds) > 15, cmds
    missing, stray = [], []
    for cmd in cmds:
        for flag, w in _words(cmd):
            if "<" in w or ":" in w or w.startswith("-") or "/" not in w and not w.endswith((".toml", ".sh", ".py")):
                continue
            if flag in OUTPUT_FLAGS:
                if not w.startswith(("runs/", "logs/")):
                    stray.append(f"{w!r} in: {cmd}")
            elif not w.startswith(("runs/", "logs/")) and not (ROOT / w).exists():
                missing.append(f"{w!r} in: {cmd}")
    assert not missing, missing
    assert not stray, f"outputs outside runs/: {stray}"
    ignored = (ROOT / ".gitignore").read_text().split()
    assert "runs/" in ignored and "logs/" in ignored


@pytest.mark.parametrize("cmd", QUICK)
def test_quick_examples_run_as_written(cmd):
    assert cmd in _commands(), f"not in the README any more: {cmd}"
    argv = shlex.split(cmd)
    argv[0] = str(VENV_BIN / argv[0].removeprefix(".venv/bin/"))
    p = subprocess.run(argv, cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip(), p.stderr
