"""Atomic output files: a write either replaces the target completely or leaves it as it was.

Every file slowfast writes goes through :func:`write_bytes` (see docs/reference/io.md):
a temporary file in the target's own directory (so the rename never crosses a file
system), flushed, ``fsync``-ed, checked, then renamed over the target. A failure raises
:class:`OutputError`, one line naming the path and the reason. :func:`check_writable`
is the same test before any work (:class:`~slowfast.errors.ParameterError`, exit 2).

Serialising happens in memory first, so HDF5's own behaviour on a full disk cannot
arise. This module imports nothing of slowfast but :mod:`slowfast.errors`.
"""

from __future__ import annotations

import contextlib
import errno
import glob
import io
import json
import os
import secrets
import socket
import stat
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError, SlowfastError

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.figure import Figure

_PNG = b"\x89PNG\r\n\x1a\n"


class OutputError(SlowfastError):
    """An output file could not be written; the previous file, if any, is unchanged."""

    #: the command's exit status: not 2 (a usage error), since the work itself was done
    exit_status = 1


def _one_line(exc: BaseException) -> str:
    return (str(exc) or type(exc).__name__).strip().splitlines()[0]


def _why(exc: OSError) -> str:
    """The one-line reason of an OS error (h5py's messages run over several lines)."""
    return exc.strerror or _one_line(exc)


def _target(path: str | os.PathLike) -> Path:
    """Where the bytes end up: through a symbolic link, so that the link stays a link."""
    p = Path(path)
    return Path(os.path.realpath(p)) if p.is_symlink() else p


def _refusal(target: Path) -> str | None:
    """Why ``target`` must not be replaced, or None."""
    try:
        st = target.stat()
    except FileNotFoundError:
        return None
    except OSError as exc:
        return _why(exc)
    if stat.S_ISDIR(st.st_mode):
        return "is a directory"
    if not stat.S_ISREG(st.st_mode):
        # a device (/dev/full), a FIFO, a socket: renaming over it would remove it
        return "is not a regular file (a device, FIFO or socket)"
    if not st.st_mode & 0o222:
        # replacing it would succeed in a writable directory, even for root; a file
        # made read-only is one its owner means to keep
        return "is read-only"
    return None


_STEM = 96  # characters of the target's name kept in its temporary file's name


def _part_name(target: Path) -> Path:
    """``.NAME.HOST.PID.TOKEN.part``, NAME cut short so that a target whose own name is
    near the file system's limit still gets a temporary file."""
    return target.with_name(f".{target.name[:_STEM]}.{socket.gethostname()}.{os.getpid()}."
                            f"{secrets.token_hex(4)}.part")


def _write_all(fh: io.BufferedWriter, data: bytes) -> None:
    """The one place the bytes are written (a test makes it fail half way)."""
    fh.write(data)


def _fsync_dir(directory: Path) -> None:
    """Make the rename itself durable (not supported everywhere: best effort)."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def abandoned_parts(directory: Path, pattern: str) -> Iterator[Path]:
    """The ``.<name>.<host>.<pid>.<token>.part`` files in ``directory`` matching
    ``pattern`` left by processes of this host that no longer run."""
    host = socket.gethostname()
    for part in directory.glob(pattern):
        # read from the right: names and host names may both contain dots, pids do not
        head, _, pid = part.name[1:-len(".part")].rpartition(".")[0].rpartition(".")
        if pid.isdigit() and head.endswith(f".{host}") and not _alive(int(pid)):
            yield part


def _remove_stale_parts(target: Path) -> None:
    """Temporary files of ``target`` left by processes of this host that were killed."""
    for part in abandoned_parts(target.parent, f".{glob.escape(target.name[:_STEM])}.*.part"):
        with contextlib.suppress(OSError):
            part.unlink()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def write_bytes(path: str | os.PathLike, data: bytes, *,
                check: Callable[[Path], None] | None = None,
                fill: Callable[[Path], None] | None = None) -> Path:
    """Write ``data`` to ``path`` atomically; return ``path``.

    ``fill(tmp)``, if given, writes the temporary file itself instead of ``data`` (output
    too large to serialise in memory first). ``check(tmp)`` runs on the complete
    temporary file before the rename and raises (anything) if it is unusable. On any
    failure the temporary file is removed, the previous ``path`` is untouched and
    :class:`OutputError` names ``path`` and the reason.
    """
    shown = Path(path)
    try:
        target = _target(shown)
    except OSError as exc:  # a name too long, a loop of links, ...
        raise OutputError(f"cannot write {shown}: {_why(exc)}") from None
    if why := _refusal(target):
        raise OutputError(f"cannot write {shown}: it {why}")  # e.g. made read-only meanwhile
    if not target.parent.is_dir():
        raise OutputError(f"cannot write {shown}: directory {target.parent} does not exist")
    _remove_stale_parts(target)
    tmp = _part_name(target)
    try:
        with open(tmp, "xb") as fh:  # O_EXCL, and the umask's permissions
            _write_all(fh, data)
            if fill is not None:
                fill(tmp)
            fh.flush()
            os.fsync(fh.fileno())
        if fill is None and os.path.getsize(tmp) != len(data):  # bytes lost quietly
            raise OSError(errno.EIO, f"{os.path.getsize(tmp)} of {len(data)} bytes written")
        if check is not None:
            try:
                check(tmp)
            except Exception as exc:  # noqa: BLE001 - any failure to read back is damage
                raise OSError(errno.EIO, "the written file does not read back "
                              f"({(str(exc) or type(exc).__name__).splitlines()[0]})") from None
        with contextlib.suppress(OSError):  # the previous file's permissions, if any
            os.chmod(tmp, stat.S_IMODE(target.stat().st_mode))
        os.replace(tmp, target)
    except OSError as exc:
        raise OutputError(f"cannot write {shown}: {_why(exc)} (any previous file is "
                          "unchanged)") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()  # a failure, or an interrupt, mid-write
    _fsync_dir(target.parent)
    return shown


def write_text(path: str | os.PathLike, text: str) -> Path:
    """``text`` (UTF-8) to ``path``, atomically."""
    data = text.encode("utf-8")

    def check(tmp: Path) -> None:
        if tmp.read_bytes() != data:
            raise ValueError("its contents differ from what was written")

    return write_bytes(path, data, check=check)


def write_json(path: str | os.PathLike, obj: Any, **dumps: Any) -> Path:
    """``obj`` as JSON to ``path`` (``json.dumps`` keywords), atomically; it must parse back."""
    data = (json.dumps(obj, **dumps) + "\n").encode("utf-8")
    return write_bytes(path, data, check=lambda tmp: json.loads(tmp.read_bytes()))


def write_netcdf(path: str | os.PathLike, ds: xr.Dataset, *, stream: bool = False) -> Path:
    """``ds`` as netCDF 4 (h5netcdf) to ``path``, atomically; the file must reopen with the
    same variables and sizes. ``stream``: xarray writes the temporary file chunk by chunk
    (a dask-backed ``ds`` larger than memory) instead of serialising it in memory."""
    import dask
    import xarray as xr

    def check(tmp: Path) -> None:
        with xr.open_dataset(tmp, engine="h5netcdf") as back:
            if set(back.variables) != set(ds.variables) or dict(back.sizes) != dict(ds.sizes):
                raise ValueError("its variables differ from what was written")

    # under a synchronous dask scheduler: on a dask worker xarray would otherwise take
    # its write lock from the scheduler
    with dask.config.set(scheduler="synchronous"):
        data = b"" if stream else bytes(ds.to_netcdf(engine="h5netcdf"))
        return write_bytes(path, data, check=check, fill=(lambda tmp: ds.to_netcdf(
            tmp, engine="h5netcdf")) if stream else None)


def save_figure(fig: Figure, path: str | os.PathLike, **savefig: Any) -> Path:
    """``fig.savefig`` into memory, then to ``path`` atomically (format from the suffix)."""
    path = Path(path)
    fmt = savefig.pop("format", None) or path.suffix.lstrip(".").lower() or "png"
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, **savefig)

    def check(tmp: Path) -> None:
        with open(tmp, "rb") as fh:
            if fmt == "png" and fh.read(len(_PNG)) != _PNG:
                raise ValueError("not a PNG file")

    return write_bytes(path, buf.getvalue(), check=check)


def check_writable(path: str | os.PathLike, flag: str | None = None, *,
                   make_parent: bool = False, label: str | None = None) -> Path:
    """Refuse, before any work, an output path that could not be written.

    Raises :class:`~slowfast.errors.ParameterError` (``flag`` names it, else the path)
    if the path is a directory, a non-regular or read-only file, or lies in a directory
    that is missing (with ``make_parent``: cannot be created) or where no file can be
    created. The test creates and removes a file there: the only check that holds for
    every user, root too, and read-only mounts.
    """
    shown = str(path)
    name = label or (f"{flag} {shown}" if flag else shown)
    if not shown.strip():
        raise ParameterError(f"{flag or 'the output path'} must not be empty")
    if shown.endswith(("/", os.sep)):  # Path() drops a trailing slash
        raise ParameterError(f"{name}: is a directory; it must name a file")
    try:
        probe_dir = _where_to_probe(Path(path), name, make_parent)
    except OSError as exc:  # a name too long, a loop of links, ...
        raise ParameterError(f"{name}: {_why(exc)}") from None
    probe = probe_dir / f".slowfast-probe.{os.getpid()}.{secrets.token_hex(4)}"
    try:
        os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    except OSError as exc:
        raise ParameterError(f"{name}: cannot create a file in {probe_dir} ({_why(exc)})") from None
    with contextlib.suppress(OSError):
        probe.unlink()
    return Path(path)


def _where_to_probe(path: Path, name: str, make_parent: bool) -> Path:
    """The existing directory a file for ``path`` would be created in (the first existing
    ancestor, with ``make_parent``), after the checks that need no probe file."""
    target = _target(path)
    if why := _refusal(target):
        raise ParameterError(f"{name}: {why}; it must name a regular, writable file")
    here = target.parent.absolute()
    found = next((p for p in (here, *here.parents) if p.exists()), None)
    if found != here and (not make_parent or found is None):
        raise ParameterError(f"{name}: directory {target.parent} does not exist")
    if found is not None and not found.is_dir():
        raise ParameterError(f"{name}: {found} is not a directory")
    # every name still to be made, the file's and the missing directories', must fit
    limit = _name_max(found)
    for part in (*here.relative_to(found).parts, target.name):
        if limit and len(os.fsencode(part)) > limit:
            raise OSError(errno.ENAMETOOLONG, f"a name of {len(os.fsencode(part))} bytes; "
                          f"at most {limit} here")
    return found


def _name_max(directory: Path) -> int | None:
    with contextlib.suppress(OSError, ValueError, AttributeError):
        return os.pathconf(directory, "PC_NAME_MAX")
    return None


def check_directory(path: str | os.PathLike, flag: str | None = None,
                    files: tuple[str, ...] = ()) -> Path:
    """Refuse, before any work, an output directory (and named files in it) that could not
    be written: see :func:`check_writable`; the directory may not exist yet."""
    name = f"{flag} {path}" if flag else str(path)
    d = Path(path)
    if d.exists() and not d.is_dir():
        raise ParameterError(f"{name}: exists and is not a directory")
    for f in files or (".slowfast-probe",):
        check_writable(d / f, make_parent=True, label=f"{name}: {f}" if files else name)
    return d
