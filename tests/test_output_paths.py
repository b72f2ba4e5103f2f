"""Odd paths and faults when writing (geoml_math.adapters._paths).

One class of fault per block: stale temporaries from killed writes, long
names, symbolic links and special files, NUL bytes and non-UTF-8 names, and
a write that fails (disk full, permission denied) half way.
"""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import tempfile
import textwrap

import geoml_math.adapters as adapters
import numpy as np
import pytest
from geoml_math.adapters import _files, _paths
from geoml_math.adapters._files import atomic_output, read_mesh, write_mesh
from geoml_math.adapters._paths import check_not_source
from hypothesis import given, settings
from hypothesis import strategies as st

from tests._meshes import box
from tests.conftest import FIXTURES

REAL = FIXTURES / "real"


def _leftovers(directory):
    """The temporaries left in ``directory``."""
    return sorted(p.name for p in directory.iterdir() if p.name.endswith(".part"))


def _run_killed(script: str, sig: int, *args) -> subprocess.CompletedProcess:
    """Run ``script``, wait for its first line, send it ``sig``."""
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(script), *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert line, proc.stderr.read()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(proc.args, proc.returncode, line + out, err)


# A write_mesh whose STL writer writes half a file, says so, and waits.
_SLOW_WRITE = """
    import sys, time
    import geoml_math.adapters._files as files

    def slow(stream, points, triangles):
        stream.write(b"solid half")
        stream.flush()
        print("writing", flush=True)
        time.sleep(60)

    files.write_stl = slow
"""


# -- stale temporaries: a killed write never trips a later one ---------------


def test_stale_temporary_from_a_sigkilled_write_does_not_trip_a_later_write(
    tmp_path,
):
    out = tmp_path / "shell.stl"
    out.write_bytes(b"the old file")
    script = (
        _SLOW_WRITE
        + """
    files.write_mesh(sys.argv[1], [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    """
    )
    done = _run_killed(script, signal.SIGKILL, out)
    assert done.returncode == -signal.SIGKILL
    assert out.read_bytes() == b"the old file"  # never half a file
    stale = _leftovers(tmp_path)
    assert len(stale) == 1 and stale[0].startswith(".shell.stl.")
    assert (tmp_path / stale[0]).read_bytes() == b"solid half"
    # a later run neither reuses nor minds it
    pts, tri = box()
    write_mesh(out, pts, tri)
    assert read_mesh(out)[1].shape == (12, 3)
    assert _leftovers(tmp_path) == stale
    assert (tmp_path / stale[0]).read_bytes() == b"solid half"


def test_stale_temporary_with_any_old_fixed_name_is_not_in_the_way(tmp_path):
    out = tmp_path / "shell.obj"
    # what a fixed-name scheme would have used, as a file and as a directory
    (tmp_path / ".shell.obj.part").write_text("stale")
    (tmp_path / ".shell.obj.part.obj").mkdir()
    write_mesh(out, *box())
    assert read_mesh(out)[1].shape == (12, 3)
    assert (tmp_path / ".shell.obj.part").read_text() == "stale"


def test_stale_temporaries_are_unique_per_write(tmp_path):
    out = tmp_path / "o.ply"
    with atomic_output(out) as first, atomic_output(out) as second:
        assert first != second
        assert first.parent == second.parent == tmp_path
        first.write_text("one")
        second.write_text("two")
    assert out.read_text() == "one"  # the outer block ends last
    assert _leftovers(tmp_path) == []


@pytest.mark.parametrize(
    ("sig", "status", "said"),
    [(signal.SIGTERM, 143, "SIGTERM"), (signal.SIGINT, 130, "Ctrl-C")],
    ids=["sigterm", "ctrl-c"],
)
def test_stale_temporary_is_removed_when_the_cli_is_terminated_mid_write(
    tmp_path, sig, status, said
):
    out = tmp_path / "clean.stl"
    script = (
        _SLOW_WRITE
        + """
    from geoml_math.cli import main
    sys.exit(main(["clean", "-q", sys.argv[1], "-o", sys.argv[2]]))
    """
    )
    done = _run_killed(script, sig, REAL / "7_8ths_cube.stl", out)
    assert done.returncode == status, done.stderr
    assert done.stderr.strip() == f"geoml-math clean: stopped by {said}"
    assert list(tmp_path.iterdir()) == []


def test_stale_temporary_is_removed_on_keyboard_interrupt_in_the_library(tmp_path):
    out = tmp_path / "o.off"
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(out) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


# -- long names: the temporary's name is short --------------------------------


@pytest.mark.parametrize("fmt", ["stl", "obj", "ply", "off", "dxf"])
def test_long_output_name_of_250_characters_is_written(tmp_path, fmt):
    out = tmp_path / ("n" * (249 - len(fmt)) + "." + fmt)
    assert len(out.name) == 250
    pts, tri = box()
    if fmt == "dxf":
        adapters.write_dxf(out, pts, tri)
        assert adapters.read_dxf(out).triangles.shape == (12, 3)
    else:
        write_mesh(out, pts, tri)
        assert read_mesh(out)[1].shape == (12, 3)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_long_output_name_of_255_bytes_is_written(tmp_path):
    # 255 bytes, the most a name may hold (NAME_MAX), in two-byte characters
    out = tmp_path / ("å" * 125 + "a.stl")
    assert len(os.fsencode(out.name)) == 255
    with atomic_output(out) as tmp:
        assert len(os.fsencode(tmp.name)) <= 1 + 80 + 1 + 8 + 5
        tmp.write_text("all")
    assert out.read_text() == "all"
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_long_output_name_beyond_name_max_is_the_systems_error(tmp_path):
    out = tmp_path / ("n" * 256 + ".stl")
    with pytest.raises(OSError, match="File name too long") as info:
        write_mesh(out, *box())
    assert info.value.errno == errno.ENAMETOOLONG
    assert list(tmp_path.iterdir()) == []


# -- symbolic links and special files -----------------------------------------


def test_symlink_output_is_written_through_and_the_link_kept(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "links").mkdir()
    target = tmp_path / "data" / "shell.obj"
    target.write_text("old")
    os.chmod(target, 0o640)
    link = tmp_path / "links" / "latest.obj"
    link.symlink_to(os.path.join("..", "data", "shell.obj"))
    assert write_mesh(link, *box()) == link
    assert link.is_symlink() and os.readlink(link) == "../data/shell.obj"
    assert read_mesh(target)[1].shape == (12, 3)
    assert target.stat().st_mode & 0o777 == 0o640  # the target's own mode
    assert [p.name for p in (tmp_path / "data").iterdir()] == ["shell.obj"]
    assert [p.name for p in (tmp_path / "links").iterdir()] == ["latest.obj"]


def test_symlink_chain_is_followed_to_its_end(tmp_path):
    end = tmp_path / "end.ply"
    end.write_text("old")
    (tmp_path / "middle.ply").symlink_to("end.ply")
    (tmp_path / "first.ply").symlink_to("middle.ply")
    write_mesh(tmp_path / "first.ply", *box())
    assert (tmp_path / "first.ply").is_symlink()
    assert (tmp_path / "middle.ply").is_symlink()
    assert read_mesh(end)[1].shape == (12, 3)


def test_symlink_dangling_gets_its_target_created(tmp_path):
    link = tmp_path / "out.stl"
    link.symlink_to("made.stl")
    write_mesh(link, *box())
    assert link.is_symlink()
    assert read_mesh(tmp_path / "made.stl")[1].shape == (12, 3)


def test_symlink_dangling_into_a_missing_directory_says_so(tmp_path):
    link = tmp_path / "out.stl"
    link.symlink_to("gone/made.stl")
    with pytest.raises(FileNotFoundError, match="gone.* does not exist"):
        write_mesh(link, *box())
    assert link.is_symlink() and list(tmp_path.iterdir()) == [link]


def test_symlink_loop_is_refused(tmp_path):
    (tmp_path / "a.stl").symlink_to("b.stl")
    (tmp_path / "b.stl").symlink_to("a.stl")
    with pytest.raises(ValueError, match=r"a\.stl: is a symbolic link loop"):
        write_mesh(tmp_path / "a.stl", *box())
    with pytest.raises(ValueError, match=r"a\.stl: is a symbolic link loop"):
        read_mesh(tmp_path / "a.stl")


@pytest.fixture
def fifo(tmp_path):
    path = tmp_path / "pipe.stl"
    os.mkfifo(path)
    return path


def test_special_file_fifo_as_output_is_refused_and_kept(tmp_path, fifo):
    # opening a FIFO to write would block; nothing opens it
    with pytest.raises(ValueError, match=r"pipe\.stl: is a FIFO \(named pipe\)"):
        write_mesh(fifo, *box())
    dxf = tmp_path / "pipe.dxf"
    os.mkfifo(dxf)
    with pytest.raises(ValueError, match=r"pipe\.dxf: is a FIFO"):
        adapters.write_dxf(dxf, *box())
    assert fifo.is_fifo() and dxf.is_fifo()
    assert sorted(tmp_path.iterdir()) == [dxf, fifo]


def test_special_file_fifo_as_input_is_refused(fifo):
    with pytest.raises(ValueError, match=r"pipe\.stl: is a FIFO .* not a file"):
        read_mesh(fifo)


def test_special_file_device_as_output_is_refused():
    with pytest.raises(ValueError, match="/dev/null: is a character device"):
        write_mesh("/dev/null", *box(), format="stl")
    assert os.path.exists("/dev/null")


def test_special_file_directory_as_output_is_refused(tmp_path):
    (tmp_path / "out.stl").mkdir()
    with pytest.raises(ValueError, match=r"out\.stl: is a directory"):
        write_mesh(tmp_path / "out.stl", *box())
    with pytest.raises(ValueError, match=r"out\.stl: is a directory"):
        read_mesh(tmp_path / "out.stl")
    assert (tmp_path / "out.stl").is_dir()


def test_special_file_behind_a_symlink_is_refused_naming_both(tmp_path, fifo):
    link = tmp_path / "link.stl"
    link.symlink_to(fifo)
    with pytest.raises(ValueError, match=r"link\.stl \(a symbolic link to .*pipe"):
        write_mesh(link, *box())
    (tmp_path / "null.stl").symlink_to("/dev/null")
    with pytest.raises(ValueError, match="a symbolic link to /dev/null.*device"):
        write_mesh(tmp_path / "null.stl", *box())


@pytest.mark.parametrize("how", ["same", "dotted", "symlink", "hardlink", "linked"])
def test_source_is_never_overwritten_by_any_name(tmp_path, how):
    (tmp_path / "sub").mkdir()
    src = write_mesh(tmp_path / "in.obj", *box())
    before = src.read_bytes()
    out = {
        "same": src,
        "dotted": tmp_path / "sub" / ".." / "in.obj",
        "symlink": tmp_path / "sub" / "link.obj",
        "hardlink": tmp_path / "sub" / "hard.obj",
        "linked": tmp_path / "out.obj",
    }[how]
    source = src
    if how == "symlink":
        out.symlink_to(src)
    elif how == "hardlink":
        os.link(src, out)
    elif how == "linked":  # the source given through a link to the output
        out.write_bytes(before)
        source = tmp_path / "sub" / "alias.obj"
        source.symlink_to(out)
    pts, tri = box(hi=(2, 2, 2))
    with pytest.raises(ValueError, match="refusing to overwrite the input"):
        write_mesh(out, pts, tri, source=source)
    with pytest.raises(ValueError, match="refusing to overwrite the input"):
        adapters.write_dxf(out, pts, tri, source=source)
    assert src.read_bytes() == before
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path / "sub") == []


def test_source_elsewhere_is_no_obstacle(tmp_path):
    src = write_mesh(tmp_path / "in.obj", *box())
    out = write_mesh(tmp_path / "out.obj", *box(), source=src)
    check_not_source(tmp_path / "new.obj", src)  # not there yet: fine
    assert out.read_bytes() == src.read_bytes()


# -- NUL bytes and names that are not UTF-8 -----------------------------------

_NUL_CALLS = {
    "read_mesh": lambda p: adapters.read_mesh(p),
    "write_mesh": lambda p: adapters.write_mesh(p, *box()),
    "write_dxf": lambda p: adapters.write_dxf(p, *box()),
    "read_dxf": lambda p: adapters.read_dxf(p),
    "mesh_format": lambda p: _files.mesh_format(p),
    "atomic_output": lambda p: atomic_output(p).__enter__(),
}


@pytest.mark.parametrize("kind", [str, bytes])
@pytest.mark.parametrize("call", list(_NUL_CALLS))
def test_nul_byte_in_a_path_is_a_value_error_naming_the_argument(tmp_path, kind, call):
    path = os.path.join(tmp_path, "sh\0ell.stl")
    path = path.encode() if kind is bytes else path
    with pytest.raises(ValueError, match=r"^path holds a NUL byte.*sh\\x00ell"):
        _NUL_CALLS[call](path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kind", [str, bytes])
def test_nul_byte_in_the_source_path_names_source(tmp_path, kind):
    source = "in\0put.obj" if kind is str else b"in\0put.obj"
    for write in (adapters.write_mesh, adapters.write_dxf):
        with pytest.raises(ValueError, match="^source holds a NUL byte"):
            write(tmp_path / "o.obj", *box(), source=source)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("bad", [None, 3, 1.5, ["a.stl"]])
def test_nul_byte_check_refuses_a_path_of_the_wrong_type(bad):
    with pytest.raises(TypeError, match="path must be a file path .* got"):
        read_mesh(bad)
    with pytest.raises(TypeError, match="path must be a file path .* got"):
        write_mesh(bad, *box())


def test_nul_byte_check_refuses_an_empty_path():
    with pytest.raises(ValueError, match="path is empty"):
        read_mesh("")
    with pytest.raises(ValueError, match="path is empty"):
        write_mesh(b"", *box(), format="stl")


@pytest.mark.parametrize("fmt", ["stl", "obj", "ply", "off"])
def test_non_utf8_file_name_round_trips_as_bytes_and_as_str(tmp_path, fmt):
    raw = os.path.join(os.fsencode(tmp_path), b"gruvomr\xe5de." + fmt.encode())
    pts, tri = box()
    written = write_mesh(raw, pts, tri)
    assert os.listdir(os.fsencode(tmp_path)) == [os.path.basename(raw)]
    assert os.fsencode(written) == raw
    for name in (raw, os.fsdecode(raw), written):
        back_pts, back_tri = read_mesh(name)
        np.testing.assert_array_equal(back_pts[back_tri], pts[tri])


def test_non_utf8_file_name_round_trips_through_dxf(tmp_path):
    raw = os.path.join(os.fsencode(tmp_path), b"gruvomr\xe5de.dxf")
    adapters.write_dxf(raw, *box())
    assert adapters.read_dxf(raw).triangles.shape == (12, 3)


# -- a write that fails half way: disk full, permission denied ----------------


def _half_then(error):
    def writer(stream, points, triangles):
        stream.write(b"solid half")
        raise error

    return writer


@pytest.mark.parametrize("existed", [True, False], ids=["replacing", "new"])
def test_disk_full_during_a_write_leaves_the_destination_as_it_was(
    tmp_path, monkeypatch, existed
):
    out = tmp_path / "o.stl"
    if existed:
        out.write_bytes(b"the old file")
    full = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    monkeypatch.setattr(_files, "write_stl", _half_then(full))
    with pytest.raises(OSError) as info:
        write_mesh(out, *box())
    message = str(info.value)
    assert message.startswith(f"{out}: writing failed (No space left on device)")
    assert ("unchanged" if existed else "no file was made") in message
    assert info.value.errno == errno.ENOSPC
    assert info.value.__cause__ is full
    assert [p.name for p in tmp_path.iterdir()] == (["o.stl"] if existed else [])
    if existed:
        assert out.read_bytes() == b"the old file"


def test_disk_full_seen_only_when_flushing_leaves_the_destination(
    tmp_path, monkeypatch
):
    out = tmp_path / "o.ply"
    out.write_bytes(b"the old file")

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(_paths.os, "fsync", full)
    with pytest.raises(OSError, match=r"o\.ply: writing failed \(No space left"):
        write_mesh(out, *box())
    assert out.read_bytes() == b"the old file"
    assert [p.name for p in tmp_path.iterdir()] == ["o.ply"]


def test_disk_full_check_permission_denied_while_writing_is_a_permission_error(
    tmp_path, monkeypatch
):
    out = tmp_path / "o.stl"
    denied = PermissionError(errno.EACCES, os.strerror(errno.EACCES))
    monkeypatch.setattr(_files, "write_stl", _half_then(denied))
    with pytest.raises(PermissionError, match=r"o\.stl: writing failed \(Perm"):
        write_mesh(out, *box())
    assert list(tmp_path.iterdir()) == []


def test_disk_full_check_a_directory_that_refuses_new_files(tmp_path, monkeypatch):
    out = tmp_path / "o.obj"
    out.write_text("old")

    def denied(**kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", kwargs["dir"])

    monkeypatch.setattr(_paths.tempfile, "mkstemp", denied)
    with pytest.raises(PermissionError) as info:
        write_mesh(out, *box())
    assert str(info.value) == (
        f"{out}: cannot create a file in {tmp_path} (Permission denied); "
        "the file there is unchanged"
    )
    assert out.read_text() == "old"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes in any directory")
def test_disk_full_check_a_read_only_directory(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        with pytest.raises(PermissionError, match="cannot create a file in"):
            write_mesh(locked / "o.stl", *box())
        assert list(locked.iterdir()) == []
    finally:
        os.chmod(locked, 0o700)


def test_disk_full_check_a_failed_rename_removes_the_temporary(tmp_path, monkeypatch):
    out = tmp_path / "o.off"
    out.write_text("old")

    def busy(src, dst):
        raise OSError(errno.EBUSY, os.strerror(errno.EBUSY))

    monkeypatch.setattr(_paths.os, "replace", busy)
    with pytest.raises(OSError, match=r"o\.off: writing failed \(Device or reso"):
        write_mesh(out, *box())
    monkeypatch.undo()
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["o.off"]


def test_disk_full_check_an_error_that_is_not_the_systems_passes_unchanged(
    tmp_path,
):
    import io

    with pytest.raises(io.UnsupportedOperation):
        with atomic_output(tmp_path / "o.stl") as tmp:
            with open(tmp, "rb") as stream:
                stream.write(b"x")
    assert list(tmp_path.iterdir()) == []


_NAME_BYTES = st.binary(min_size=1, max_size=255).filter(
    lambda b: b"\0" not in b and b"/" not in b
)


@settings(max_examples=25, deadline=None)
@given(name=_NAME_BYTES)
def test_long_output_name_any_valid_name_round_trips_and_leaves_nothing(name):
    pts, tri = box()
    with tempfile.TemporaryDirectory() as directory:
        out = os.path.join(os.fsencode(directory), name)
        if name in (b".", b".."):
            with pytest.raises(ValueError, match="is a directory"):
                write_mesh(out, pts, tri, format="stl")
            assert os.listdir(directory) == []
            return
        written = write_mesh(out, pts, tri, format="stl")
        assert os.listdir(os.fsencode(directory)) == [name]
        back_pts, back_tri = read_mesh(written, format="stl")
        np.testing.assert_array_equal(back_pts[back_tri], pts[tri])


def test_ctrl_c_while_the_temporary_is_made_leaves_nothing(tmp_path, monkeypatch):
    # A SIGINT landing inside mkstemp, after the file exists but before its
    # name is bound, left the temporary behind (seen once in the fuzz suite's
    # kill test): the signal is held until the name is known, then raised.
    import signal
    import tempfile

    real = tempfile.mkstemp

    def interrupted_mkstemp(*args, **kwargs):
        made = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)  # held back: delivered later
        return made

    monkeypatch.setattr(tempfile, "mkstemp", interrupted_mkstemp)
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(tmp_path / "out.stl") as tmp:
            tmp.write_bytes(b"never")
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_ctrl_c_taken_by_another_thread_while_the_temporary_is_made_leaves_nothing(
    tmp_path, monkeypatch
):
    # Fuzz seed 4, faults.kill[3]: with the signal blocked in the main thread
    # only, another thread (OpenBLAS's) took the SIGINT and Python raised the
    # KeyboardInterrupt inside mkstemp, before the name was bound.
    import signal
    import tempfile
    import threading
    import time

    stop = threading.Event()
    other = threading.Thread(target=stop.wait)  # a thread not blocking SIGINT
    other.start()
    real = tempfile.mkstemp

    def interrupted_mkstemp(*args, **kwargs):
        made = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # Python runs its handler meanwhile
        return made

    monkeypatch.setattr(tempfile, "mkstemp", interrupted_mkstemp)
    try:
        with pytest.raises(KeyboardInterrupt):
            with atomic_output(tmp_path / "out.stl") as tmp:
                tmp.write_bytes(b"never")
    finally:
        stop.set()
        other.join()
    assert sorted(p.name for p in tmp_path.iterdir()) == []
