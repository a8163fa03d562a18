"""Issue 16, faults: writes that cannot tear, outputs checked before a run, Ctrl-C, odd encodings.

In-process where the fault can be injected (click's CliRunner, monkeypatched os calls);
real processes only where the fault is the process's environment (a file size limit,
PYTHONIOENCODING, SIGINT).  Subprocess timeouts are hang guards, not assertions.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from certify import certificates
from certify.faults import RunLog
from tests.conftest import PAPER, ROOT

ONLY = ("--only", "structure.decoupled_obstacles")
GUARD = 120


def project(tmp_path: Path, name: str = "unicycle", folder: str = "systems") -> Path:
    """A project folder with one paper spec in it; returns the spec's path."""
    spec = tmp_path / folder / f"{name}.toml"
    spec.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(PAPER[name], spec)
    return spec


def leftovers(folder: Path) -> list[Path]:
    return [p for p in folder.rglob("*") if p.name.endswith(".tmp")] if folder.exists() else []


# atomic writes -------------------------------------------------------------------------
def test_concurrent_writers_never_tear_a_certificate(tmp_path):
    path = tmp_path / "proofs" / "s" / "o.json"
    payloads = [{"writer": w, "pad": "x" * (5000 + 997 * w)} for w in range(4)]
    expected = {certificates.canonical_bytes(p) for p in payloads}
    errors, seen = [], set()

    def writer(cert):
        try:
            for _ in range(150):
                certificates.write(path, cert)
        except Exception as exc:  # collected: a shared temp name gives FileNotFoundError here
            errors.append(exc)

    def reader(stop):
        while not stop.is_set():
            if path.exists():
                seen.add(path.read_bytes())

    stop = threading.Event()
    watch = threading.Thread(target=reader, args=(stop,))
    watch.start()
    threads = [threading.Thread(target=writer, args=(p,)) for p in payloads]
    for t in threads:
        t.start()
    for t in threads:
        t.join(GUARD)
    stop.set()
    watch.join(GUARD)
    assert errors == []
    assert seen and seen <= expected  # every read saw one whole certificate
    assert path.read_bytes() in expected and leftovers(tmp_path) == []


@pytest.mark.parametrize("call", ["write", "fsync", "replace"])
def test_a_failed_write_leaves_the_old_certificate_and_no_temp_file(tmp_path, monkeypatch, call):
    path = tmp_path / "proofs" / "s" / "o.json"
    certificates.write(path, {"old": 1})
    old = path.read_bytes()

    def full(*_args, **_kw):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(certificates.os, call, full)
    with pytest.raises(certificates.WriteError, match="No space left on device"):
        certificates.write(path, {"new": 2})
    monkeypatch.undo()
    assert path.read_bytes() == old and leftovers(tmp_path) == []


def test_an_interrupted_write_leaves_no_temp_file(tmp_path, monkeypatch):
    path = tmp_path / "proofs" / "s" / "o.json"

    def interrupt(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(certificates.os, "fsync", interrupt)
    with pytest.raises(KeyboardInterrupt):
        certificates.write(path, {"new": 2})
    monkeypatch.undo()
    assert not path.exists() and leftovers(tmp_path) == []


# outputs checked before the run ----------------------------------------------------------
def test_run_refuses_proofs_outside_the_specs_project(tmp_path, cli):
    spec = project(tmp_path / "a")
    run = cli("run", spec, *ONLY, "--proofs", tmp_path / "b" / "proofs")
    assert run.exit_code == 2 and run.exception is None and "Traceback" not in run.stderr
    assert "outside" in run.stderr and "certify check would reject" in run.stderr
    assert not (tmp_path / "b").exists()


def test_run_and_check_agree_inside_a_project(tmp_path, cli):
    spec = project(tmp_path)
    run = cli("run", spec, *ONLY, "--proofs", tmp_path / "proofs", "--json")
    assert run.exit_code == 0, run.stderr
    path = json.loads(run.stdout)["obligations"][0]["certificate"]
    check = cli("check", tmp_path / "proofs")
    assert check.exit_code == 0 and "1 accepted, 0 rejected" in check.stdout and Path(path).is_file()


def test_junit_into_a_missing_folder_creates_it(tmp_path, cli):
    spec = project(tmp_path)
    run = cli("run", spec, *ONLY, "--proofs", tmp_path / "proofs", "--junit", tmp_path / "reports" / "j.xml")
    assert run.exit_code == 0, run.stderr
    assert (tmp_path / "reports" / "j.xml").read_text().startswith("<?xml")


@pytest.mark.parametrize("where", ["is_a_folder", "under_a_file", "device_full"])
def test_unwritable_junit_is_refused_before_the_run(tmp_path, cli, where):
    spec = project(tmp_path)
    (tmp_path / "afile").write_text("x")
    junit = {"is_a_folder": tmp_path,
             "under_a_file": tmp_path / "afile" / "j.xml", "device_full": Path("/dev/full")}[where]
    if where == "device_full" and not junit.exists():
        pytest.skip("no /dev/full")
    run = cli("run", spec, *ONLY, "--proofs", tmp_path / "proofs", "--junit", junit)
    assert run.exit_code == 2 and run.exception is None and "Traceback" not in run.stderr
    assert "--junit" in run.stderr and (where == "is_a_folder" or run.stderr.count("\n") == 1)
    if where != "device_full":  # /dev/full accepts the check and fails on the write, after the run
        assert not (tmp_path / "proofs").exists()


@pytest.mark.parametrize("proofs", ["a_file", "under_a_file"])
def test_unwritable_proofs_is_refused_before_the_run(tmp_path, cli, proofs):
    spec = project(tmp_path)
    (tmp_path / "blocker").write_text("x")
    folder = tmp_path / "blocker" if proofs == "a_file" else tmp_path / "blocker" / "proofs"
    run = cli("run", spec, *ONLY, "--proofs", folder)
    assert run.exit_code == 2 and run.exception is None and "--proofs" in run.stderr
    assert (tmp_path / "blocker").read_text() == "x"


@pytest.mark.parametrize("code", [errno.EROFS, errno.ENOSPC, errno.EFBIG])
def test_a_write_fault_during_the_run_is_exit_2_without_leftovers(tmp_path, cli, monkeypatch, code):
    spec = project(tmp_path)
    real_fsync = os.fsync

    def failing(fd):
        if os.path.basename(os.readlink(f"/proc/self/fd/{fd}")).startswith(".structure"):
            raise OSError(code, os.strerror(code))
        return real_fsync(fd)

    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc/self/fd")
    monkeypatch.setattr(certificates.os, "fsync", failing)
    run = cli("run", spec, *ONLY, "--proofs", tmp_path / "proofs")
    monkeypatch.undo()
    assert run.exit_code == 2 and run.exception is None, run.stderr
    assert "cannot write the certificate" in run.stderr and os.strerror(code) in run.stderr
    assert leftovers(tmp_path) == [] and not list((tmp_path / "proofs").rglob("*.json"))


def test_a_file_size_limit_is_exit_2_without_leftovers(tmp_path):
    import resource

    spec = project(tmp_path)

    def limit():
        resource.setrlimit(resource.RLIMIT_FSIZE, (64, 64))

    done = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(spec), *ONLY, "--proofs",
                           str(tmp_path / "proofs")], capture_output=True, text=True, timeout=GUARD,
                          preexec_fn=limit, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert done.returncode == 2, done.stderr
    assert "File too large" in done.stderr and "Traceback" not in done.stderr
    assert leftovers(tmp_path) == []


# interrupts and encodings ----------------------------------------------------------------
def test_ctrl_c_exits_130_and_says_what_was_finished(tmp_path, cli, monkeypatch):
    from certify import pipeline

    first, second = project(tmp_path, "unicycle"), project(tmp_path, "beads")
    real = pipeline.run_system

    def interrupted(system, options):
        if system.name == "unicycle":
            return real(system, options)
        options.progress(system.name, "structure.decoupled_obstacles")
        options.progress(system.name, "inputs.decoupled")
        raise KeyboardInterrupt

    monkeypatch.setattr(pipeline, "run_system", interrupted)
    run = cli("run", first, second, *ONLY, "--proofs", tmp_path / "proofs")
    assert run.exit_code == 130 and "Aborted" not in run.stderr + run.stdout
    assert "finished: unicycle (1 obligation)" in run.stderr
    assert "interrupted in beads during inputs.decoupled after structure.decoupled_obstacles" in run.stderr


def test_run_log_summaries():
    log = RunLog()
    assert log.summary().startswith("finished: no system")
    log.obligation("a", "x")
    log.system_done("a", 3)
    log.obligation("b", "y")
    assert log.summary().startswith("finished: a (3 obligations); interrupted in b during y;")
    log.reset()  # each run starts a fresh log (the CLI's log is per process, runs in-process share it)
    assert log.summary().startswith("finished: no system;")


@pytest.mark.slow
def test_a_real_sigint_exits_130(tmp_path):
    spec = project(tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "certify.cli", "run", str(spec), "--proofs", str(tmp_path / "proofs")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                            env={**os.environ, "PYTHONPATH": str(ROOT)},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        proc.wait(3)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=GUARD)
    assert proc.returncode in (0, 3, 130) and "Traceback" not in err
    if proc.returncode == 130:
        assert "interrupted" in err and "finished" in err
    assert leftovers(tmp_path) == []


def test_ascii_streams_and_a_non_ascii_path_give_no_traceback(tmp_path):
    spec = project(tmp_path, folder="syst\u00e8mes")
    bad = spec.with_name("\u00fcn\u00ef.toml")
    bad.write_text(spec.read_text().replace("k = 4", "k = 0"))
    env = {**os.environ, "PYTHONIOENCODING": "ascii", "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-m", "certify.cli", "run", str(bad), "--proofs", str(tmp_path / "proofs")],
                          capture_output=True, timeout=GUARD, env=env, cwd=tmp_path)
    err = done.stderr.decode("utf-8", "replace")  # click re-encodes an ASCII stderr as UTF-8; either is fine
    assert done.returncode == 2 and "Traceback" not in err and "UnicodeEncodeError" not in err
    assert err.count("\n") == 1 and ".toml" in err and "k=0" in err


def test_ctrl_c_in_check_exits_130(tmp_path, cli, monkeypatch):
    import certify.kernel as kernel

    spec = project(tmp_path)
    assert cli("run", spec, *ONLY, "--proofs", tmp_path / "proofs").exit_code == 0

    def interrupted(*_args):
        raise KeyboardInterrupt

    monkeypatch.setattr(kernel, "check_file", interrupted)
    run = cli("check", tmp_path / "proofs")
    assert run.exit_code == 130 and run.stderr.strip() == "certify: interrupted (Ctrl-C)"


def test_check_names_a_path_that_is_not_a_regular_file(tmp_path, cli):
    fifo = tmp_path / "x.json"
    os.mkfifo(fifo)
    run = cli("check", fifo)
    assert run.exit_code == 2 and "not a regular file or folder" in run.stderr
