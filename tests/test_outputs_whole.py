"""Outputs written all or nothing under signals as under errors, and never mixed by two runs
writing into one folder: the earlier outputs restored or the new ones whole, no temporary
file left, and the interrupt's message true to which."""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from flightplan_gis import atomic
from tests.conftest import SAMPLES

PLAN = [
    "plan", str(SAMPLES / "paddock_with_dam.geojson"), "--camera", "DJI Mavic 3 Enterprise", "--format", "all",
]  # fmt: skip


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def _hidden(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if p.name.startswith(".")]


def _group(folder: Path, text: str) -> None:
    with atomic.staged([folder / "a.txt", folder / "b.txt", folder / "c.txt"]) as temps:
        for t in temps:
            t.write_text(text)


def test_an_interrupt_in_the_middle_of_the_commit_is_held_until_it_is_whole(tmp_path, monkeypatch):
    _group(tmp_path, "old")
    real = os.replace
    calls = []

    def replace_then_interrupt(a, b):
        calls.append(b)
        if len(calls) == 2:  # a real Ctrl-C after the first file was moved aside
            os.kill(os.getpid(), signal.SIGINT)
        return real(a, b)

    monkeypatch.setattr(atomic.os, "replace", replace_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        _group(tmp_path, "new")
    # delivered only once every file was in place
    assert {n: b.decode() for n, b in _files(tmp_path).items()} == {"a.txt": "new", "b.txt": "new", "c.txt": "new"}
    assert not _hidden(tmp_path)


def test_an_interrupt_that_cannot_be_held_rolls_the_commit_back(tmp_path, monkeypatch):
    """Off the main thread (or without pthread_sigmask) an interrupt arrives at once: the
    files already moved go back and the old ones return."""
    _group(tmp_path, "old")
    real = os.replace
    calls = []

    def replace_then_raise(a, b):
        calls.append(b)
        if len(calls) == 4:  # the old three moved aside, one new one placed
            raise KeyboardInterrupt
        return real(a, b)

    monkeypatch.setattr(atomic.os, "replace", replace_then_raise)
    with pytest.raises(KeyboardInterrupt):
        _group(tmp_path, "new")
    monkeypatch.setattr(atomic.os, "replace", real)
    assert {n: b.decode() for n, b in _files(tmp_path).items()} == {"a.txt": "old", "b.txt": "old", "c.txt": "old"}
    assert not _hidden(tmp_path)


def _run(args, out, **kw):
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "flightplan_gis", *args, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, **kw,
    )  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_at_any_moment_leaves_the_old_outputs_or_the_new_ones_whole(tmp_path, sig):
    out = tmp_path / "out"
    first = _run([*PLAN, "--height", "80"], out)
    assert first.wait(timeout=300) == 0, first.stderr.read()
    old = _files(out)
    # a plan of another height: every file differs; interrupted at moments spread over the run
    whole = _run([*PLAN, "--height", "70"], tmp_path / "whole")
    t0 = time.monotonic()
    assert whole.wait(timeout=300) == 0
    span = time.monotonic() - t0
    new = _files(tmp_path / "whole")
    assert set(new) == set(old) and all(new[n] != old[n] for n in old if n.endswith((".plan", ".kml")))
    seen = set()
    for k in range(6):
        p = _run([*PLAN, "--height", "70"], out)
        time.sleep(span * (0.35 + 0.12 * k))
        p.send_signal(sig)
        p.wait(timeout=300)
        err = p.stderr.read()
        got = _files(out)
        assert not _hidden(out), _hidden(out)
        # 130, or killed by the SIGINT itself (Python may end so after it was handled): the
        # shell's $? is 130 either way
        stopped = p.returncode in (130, -signal.SIGINT)
        if got == old:
            seen.add("old")
            assert stopped and "no output was written" in err, (p.returncode, err)
        else:
            assert got == new, sorted(n for n in got if got[n] != new.get(n))
            seen.add("new")
            # (a signal as the process ends, its outputs whole, may end it with no word)
            assert p.returncode in (0, -signal.SIGINT, -signal.SIGTERM) or (stopped and "written whole" in err), (
                p.returncode,
                err,
            )
            # back to the old outputs for the next try
            for name, data in old.items():
                (out / name).write_bytes(data)
        assert "Traceback" not in err, err


@pytest.mark.slow
def test_a_second_run_into_the_same_folder_waits_for_the_first(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    held, release = threading.Event(), threading.Event()

    def hold():
        with atomic.folder_lock(out):
            held.set()
            release.wait(120)

    t = threading.Thread(target=hold)
    t.start()
    held.wait(10)
    p = _run([*PLAN, "--height", "80"], out)
    try:
        # it plans, then waits at the door; nothing of it lands while the other holds it
        deadline = time.monotonic() + 240
        line = ""
        while time.monotonic() < deadline and "waiting for another run" not in line:
            line = p.stderr.readline()
            if not line and p.poll() is not None:
                break
        assert "waiting for another run" in line, line
        time.sleep(1.0)
        assert p.poll() is None and not list(out.iterdir())
    finally:
        release.set()
        t.join()
    assert p.wait(timeout=300) == 0
    assert (out / "paddock_with_dam.plan").exists() and not _hidden(out)


def test_a_run_that_waits_too_long_is_refused_in_one_line(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    done = threading.Event()
    got: list[BaseException] = []

    def other():  # another process's lock: a second open description of the folder
        import fcntl

        fd = os.open(out, os.O_RDONLY)
        fcntl.flock(fd, fcntl.LOCK_EX)
        done.wait(30)
        os.close(fd)

    t = threading.Thread(target=other)
    t.start()
    time.sleep(0.2)
    monkeypatch.setattr(atomic, "LOCK_WAIT_S", 0.5)
    try:
        _group(out, "x")
    except Exception as exc:
        got.append(exc)
    finally:
        done.set()
        t.join()
    assert got and "another run" in str(got[0]) and "\n" not in str(got[0])
    assert not list(out.iterdir())


_IN_A_CALLBACK = """
import os, signal, sys, weakref
from flightplan_gis.cli import app
app._install_interrupts()
class Held: pass
held = Held()
def gone(_):  # a weakref's callback, as an import's module lock has: Python only prints its exceptions
    os.kill(os.getpid(), signal.{sig})
    for _ in range(100_000): pass
ref = weakref.ref(held, gone)
try:
    del held
    for _ in range(10_000_000): pass
    print("lost")
except KeyboardInterrupt:
    print("unwound")
"""


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_signal_inside_a_callback_still_unwinds_the_run(sig):
    """A signal whose handler runs inside a callback (exceptions there are printed and dropped)
    is raised again after it: the run unwinds, with no traceback on stderr."""
    run = subprocess.run(
        [sys.executable, "-c", _IN_A_CALLBACK.format(sig=sig)], capture_output=True, text=True, timeout=120
    )
    assert run.stdout.strip() == "unwound", (run.stdout, run.stderr)
    assert "Traceback" not in run.stderr, run.stderr
