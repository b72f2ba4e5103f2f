"""Fault injection for writes: killed writes and odd output paths.

``faults.kill``: ``python -m geoml_math clean`` on a mesh large enough to
take a while is sent SIGTERM, SIGINT or SIGKILL, either the moment its
temporary output appears (mid-write) or after a random delay.  After SIGTERM
or SIGINT the command must stop with one line (exit 143 / 130; or -15 when
the signal came before the command began) and leave nothing but a complete
output (or none) in the output's directory; after SIGKILL a temporary may
be left, and a second run must still succeed.  The input never changes.

``faults.path``: ``write_mesh``, ``write_dxf`` and ``clean -o`` given odd
outputs: a symbolic link (written through: the link kept, its target
replaced), a dangling link, a link to the input, a FIFO, a character device
(made with mknod in the case's directory: the machine's own ``/dev/null``
is never risked), a directory, names of 250 and 256 characters, a NUL byte,
the input itself by another spelling or a hard link, a missing directory,
an empty name.  The oracle: a clean error (ValueError, TypeError or an
OSError naming the path; exit 2 in one line) or a written file that reads
back; never a hang, never a stray temporary, never the input changed, never
a special file replaced.
"""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time
from functools import cache
from pathlib import Path

import numpy as np

from tests.fuzz.core import Case, Outcome, classify_exception, file_digest, guarded

ROOT = Path(__file__).resolve().parents[2]


@cache
def _big_sheet() -> tuple[np.ndarray, np.ndarray]:
    """A 2 x 160 x 160 triangle sheet at mine coordinates (~51,000 faces)."""
    n = 161
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    z = np.sin(x / 7.0) * np.cos(y / 5.0)
    pts = np.column_stack([x.ravel() + 6.6e6, y.ravel() + 4.4e5, z.ravel()])
    a = (np.arange(n - 1)[None, :] + n * np.arange(n - 1)[:, None]).ravel()
    tri = np.concatenate(
        [np.column_stack([a, a + 1, a + n + 1]), np.column_stack([a, a + n + 1, a + n])]
    )
    return pts, tri


def _env():
    return dict(os.environ, PYTHONPATH=str(ROOT), TF_CPP_MIN_LOG_LEVEL="3")


def make_kill(rng, index, workdir: Path) -> Case:
    from geoml_math.adapters import write_mesh

    src = workdir / "big.obj"
    write_mesh(src, *_big_sheet())
    outdir = workdir / "out"
    outdir.mkdir()
    fmt = rng.choice(["obj", "ply", "stl", "off", "dxf"])
    sig = rng.choice(["SIGTERM", "SIGTERM", "SIGKILL", "SIGINT"])
    when = (
        "mid-write" if sig == "SIGINT" or rng.random() < 0.6 else rng.uniform(0.5, 6.0)
    )
    payload = {
        "src": str(src),
        "out": str(outdir / f"clean.{fmt}"),
        "signal": sig,
        "when": when,
        "stale": rng.random() < 0.3,
    }
    return Case(
        "faults.kill",
        index,
        f"{sig} {when} writing .{fmt}",
        payload=payload,
        files=[src],
    )


def _clean_cmd(payload):
    return [
        sys.executable,
        "-m",
        "geoml_math",
        "clean",
        payload["src"],
        "-o",
        payload["out"],
        "-q",
    ]


def judge_kill(case: Case, timeout: float) -> Outcome:
    p = case.payload
    src, out = Path(p["src"]), Path(p["out"])
    outdir = out.parent
    before = file_digest(src)
    if p["stale"]:  # an old temporary from a killed run, and an old output
        (outdir / f".{out.name}.deadbeef.part").write_bytes(b"half a file")
        out.write_bytes(b"the old output")
    old = set(os.listdir(outdir))
    proc = subprocess.Popen(
        _clean_cmd(p),
        cwd=outdir,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    sent = _send_when(proc, outdir, old, p, timeout)
    try:
        stdout, stderr = proc.communicate(timeout=timeout + 60)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return Outcome(
            "hang", f"clean still running {timeout + 60:g} s after {p['signal']}"
        )
    err = stderr.decode(errors="replace")
    if file_digest(src) != before:
        return Outcome("mutated", "the input changed")
    status = proc.returncode
    if "Traceback" in err or "INTERNAL ERROR" in err:
        return Outcome("traceback", f"exit {status}: {err.strip().splitlines()[-1:]}")
    left = sorted(set(os.listdir(outdir)) - old - {out.name})
    if p["signal"] == "SIGKILL" and sent:
        again = subprocess.run(
            _clean_cmd(p),
            cwd=outdir,
            env=_env(),
            capture_output=True,
            timeout=timeout + 120,
        )
        if again.returncode not in (0, 1):
            return Outcome(
                "wrong",
                f"the run after SIGKILL exits {again.returncode}: "
                f"{again.stderr.decode(errors='replace').strip()[-300:]}",
            )
        return _output_reads(
            out, f"after SIGKILL and a second run ({left} left by the kill)"
        )
    if left:
        return Outcome("stray", f"left after {p['signal']} (exit {status}): {left}")
    expected = {"SIGTERM": (143, -15), "SIGINT": (130,)}.get(p["signal"], ())
    if sent and status not in (0, 1, *expected):
        return Outcome(
            "wrong", f"exit {status} after {p['signal']}: {err.strip()[-200:]}"
        )
    if sent and status in expected and status > 0:
        lines = [line for line in err.splitlines() if line.strip()]
        if len(lines) != 1:
            return Outcome(
                "traceback", f"{len(lines)} lines after {p['signal']}: {lines[:3]}"
            )
    if status in (0, 1):
        return _output_reads(out, "finished before the signal")
    if out.exists() and p["stale"] and out.read_bytes() != b"the old output":
        return Outcome("wrong", "the old output was replaced by an incomplete one")
    return Outcome("error", f"stopped by {p['signal']} (exit {status})")


def _send_when(proc, outdir: Path, old: set, p, timeout) -> bool:
    """Send the signal when a new file appears in ``outdir`` (mid-write) or
    after the delay; False when the process finished first."""
    sig = getattr(signal, p["signal"])
    deadline = time.monotonic() + (
        timeout + 60 if p["when"] == "mid-write" else p["when"]
    )
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if p["when"] == "mid-write" and set(os.listdir(outdir)) - old:
            break
        time.sleep(0.002)
    if proc.poll() is not None:
        return False
    proc.send_signal(sig)
    return True


def _output_reads(out: Path, when: str) -> Outcome:
    from tests.fuzz.files import read_file

    fmt = out.suffix[1:]
    _, exc, _ = guarded(lambda: read_file(out, fmt), 60)
    if exc is not None:
        return Outcome("wrong", f"{when}: the output does not read back: {exc}")
    return Outcome("valid", when)


# --- odd output paths ----------------------------------------------------------

KINDS = (
    "plain", "symlink", "dangling", "link_to_input", "fifo", "device", "link_to_device",
    "directory", "name250", "name256", "nul", "input_itself", "input_respelt",
    "hardlink_to_input", "missing_dir", "empty", "trailing_slash",
)  # fmt: skip
REFUSED = {
    "link_to_input", "fifo", "device", "link_to_device", "directory", "name256", "nul",
    "input_itself", "input_respelt", "hardlink_to_input", "missing_dir", "empty",
}  # fmt: skip
#: Either way: ``out.stl/`` is ``out.stl`` to pathlib, and a directory to open().
EITHER = {"trailing_slash"}


def make_path(rng, index, workdir: Path) -> Case:
    from geoml_math.adapters import write_dxf, write_mesh

    kind = rng.choice(KINDS)
    fmt = rng.choice(["obj", "ply", "stl", "off", "dxf"])
    how = rng.choice(["write", "cli"])
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float) + 6e6
    tri = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    src = workdir / f"in.{fmt}"
    if fmt == "dxf":
        write_dxf(src, pts, tri)
    else:
        write_mesh(src, pts, tri)
    target = _odd_path(kind, workdir, src, fmt)
    return Case(
        "faults.path",
        index,
        f"{how} to {kind} (.{fmt})",
        payload={
            "kind": kind,
            "how": how,
            "fmt": fmt,
            "src": str(src),
            "path": target,
            "dir": str(workdir),
        },
        files=[src],
    )


def _odd_path(kind, d: Path, src: Path, fmt: str) -> str:
    name = f"out.{fmt}"
    if kind == "symlink":
        (d / f"real.{fmt}").write_bytes(b"old")
        os.symlink(f"real.{fmt}", d / name)
    elif kind == "dangling":
        os.symlink(f"nowhere.{fmt}", d / name)
    elif kind == "link_to_input":
        os.symlink(src.name, d / name)
    elif kind == "fifo":
        os.mkfifo(d / name)
    elif kind in ("device", "link_to_device"):
        dev = d / (name if kind == "device" else f"null.{fmt}")
        os.mknod(dev, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        if kind == "link_to_device":
            os.symlink(dev.name, d / name)
    elif kind == "directory":
        (d / name).mkdir()
    elif kind == "name250":
        name = "n" * (250 - len(fmt) - 1) + f".{fmt}"
    elif kind == "name256":
        name = "n" * (256 - len(fmt) - 1) + f".{fmt}"
    elif kind == "nul":
        name = f"out\x00bad.{fmt}"
    elif kind == "input_itself":
        return str(src)
    elif kind == "input_respelt":
        return str(d / "." / ".." / d.name / src.name)
    elif kind == "hardlink_to_input":
        os.link(src, d / name)
    elif kind == "missing_dir":
        return str(d / "missing" / name)
    elif kind == "empty":
        return ""
    elif kind == "trailing_slash":
        return str(d / name) + "/"
    return str(d / name)


def _listing(d: Path) -> dict[str, tuple]:
    out = {}
    for entry in os.scandir(d):
        st = entry.stat(follow_symlinks=False)
        out[entry.name] = (stat.S_IFMT(st.st_mode), st.st_ino)
    return out


def judge_path(case: Case, timeout: float) -> Outcome:
    from geoml_math.adapters import read_dxf, write_dxf, write_mesh

    from tests.fuzz.cli import run_main

    p = case.payload
    d, src, kind = Path(p["dir"]), Path(p["src"]), p["kind"]
    before, listing = file_digest(src), _listing(d)
    pts = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0]], dtype=float)
    if p["how"] == "cli":
        status, out, err, exc, fired = run_main(
            ["clean", str(src), "-o", p["path"], "-q"], timeout
        )
    else:

        def write():
            if p["fmt"] == "dxf":
                return write_dxf(p["path"], pts, [[0, 1, 2]], source=src)
            return write_mesh(p["path"], pts, [[0, 1, 2]], source=src)

        _, exc, fired = guarded(write, timeout)
        status, err = None, ""
    if file_digest(src) != before:
        return Outcome("mutated", f"the input changed writing to {kind}")
    after = _listing(d)
    special = {
        n: v for n, v in listing.items() if v[0] not in (stat.S_IFREG, stat.S_IFDIR)
    }
    for name, (mode, _) in special.items():
        if after.get(name, (None,))[0] != mode:
            return Outcome("wrong", f"{name} ({kind}) was replaced by the write")
    new = set(after) - set(listing) - {Path(p["path"]).name, f"nowhere.{p['fmt']}"}
    if new:
        return Outcome("stray", f"left beside the output: {sorted(new)}")
    if fired:
        return Outcome("hang", f"writing to {kind} did not finish")
    if p["how"] == "cli":
        if exc is not None:
            return Outcome("traceback", f"main raised {type(exc).__name__}: {exc}")
        lines = [line for line in err.splitlines() if line.strip()]
        if "Traceback" in err or "INTERNAL ERROR" in err:
            return Outcome("traceback", f"{lines[-1:]}")
        usage = err.startswith("usage:") and "error:" in lines[-1]
        if status == 2 and len(lines) != 1 and not usage:
            return Outcome("traceback", f"{len(lines)} lines on stderr: {lines[:3]}")
        failed = status == 2
        message = lines[-1] if lines else ""
    else:
        failed = exc is not None
        message = str(exc) if exc is not None else ""
        if failed and not isinstance(exc, (ValueError, TypeError, OSError)):
            return classify_exception(exc, False)
    if kind in REFUSED and not failed:
        return Outcome("wrong", f"writing to {kind} was not refused")
    if failed:
        if kind not in REFUSED | EITHER:
            return Outcome("wrong", f"writing to {kind} failed: {message[:300]}")
        return Outcome("error", message[:200])
    if kind == "symlink" and not os.path.islink(p["path"]):
        return Outcome("wrong", "the symbolic link was replaced by a file")
    from tests.fuzz.files import read_file

    _, exc, _ = guarded(
        lambda: (
            read_dxf(p["path"])
            if p["fmt"] == "dxf"
            else read_file(Path(p["path"]), p["fmt"])
        ),
        30,
    )
    if exc is not None:
        return Outcome("wrong", f"the file written to {kind} does not read back: {exc}")
    return Outcome("valid", kind)


def targets():
    from tests.fuzz.files import FileTarget

    return [
        FileTarget("faults.kill", "faults", make_kill, judge_kill, weight=0.15),
        FileTarget("faults.path", "faults", make_path, judge_path, weight=1.0),
    ]
