"""The compile cache: each derivation, generated source and shared library is made once.

Directory: ``$E2H_CACHE_DIR``, default ``~/.cache/e2h-netlist``. Entries:

- ``<netlist key>.program``: the derived :class:`Program` (pickled),
  ``<netlist key>.runtime``: what a run needs of it, without sympy
  (:class:`~e2h_netlist.runtime.Runtime`: a cached compile and run of the C backend reads
  this, never the program, so it imports neither sympy nor networkx), and
  ``<netlist key>.<kind>``: text generated from it (the C source). The netlist key hashes
  everything of the netlist that reaches the equations (not its comments, descriptions,
  line numbers or variants: a program holds none of these, and the errors that name them
  are raised, never cached) and the package's own source, sympy's and numpy's versions:
  any change of the compiler itself invalidates every entry.
- ``<text key>.netlist``: a netlist as read and checked (pickled), by the hash of its text,
  its file name and the package's source; one that includes other files keeps their sha256
  and counts as missing once one of them has changed.
- ``<library key>.so`` and its ``.sha256``: the library built from a C source (kept beside
  it as ``<library key>.c``). A source cut into translation units (the C of a big circuit,
  :data:`UNIT_MARK`) is compiled unit by unit, as many at once as there are cores, then
  linked: the same functions, the same flags, in a fraction of the time. The library key hashes the source, the compiler's path and
  version, the flags and the package version; ``compiler-<id>.version`` remembers the
  version of each compiler binary, so that a cached compile starts no program at all.

Every write goes to a temporary file in the cache directory and is renamed into place
(``os.replace``), so processes building the same entry at once each leave one whole, valid
file. Every read is checked (a sha256 inside each data entry, beside each library); a
truncated or corrupted entry counts as missing and is rebuilt. The pickles are trusted:
keep the cache directory private (it is created with mode 0700).
"""
from __future__ import annotations

import hashlib
import importlib.util
import io
import json
import os
import pickle
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

from .version import __version__

if TYPE_CHECKING:  # for annotations only: the cache needs nothing of them at run time
    from .codegen.program import Program
    from .expressions import Expression
    from .netlist import Netlist

_T = TypeVar("_T")

FLAGS = ("-O2", "-fPIC", "-shared", "-ffp-contract=off")  # no -ffast-math: exact IEEE results
# Above this size (vessel trees of a thousand vessels) -O2 costs the compiler most of a
# minute for a right-hand side that is a small part of a solver step: -O1 takes about
# two thirds of the time. Both keep IEEE semantics, so the results do not change.
LARGE_SOURCE = 500_000  # characters
LARGE_FLAGS = ("-O1",) + FLAGS[1:]


def flags_for(source: str) -> tuple[str, ...]:
    return LARGE_FLAGS if len(source) > LARGE_SOURCE else FLAGS


COMPILE_TIMEOUT = 600  # s
# the lines a generated C source is cut at into translation units (codegen.straight writes
# them); what comes before the first one starts every unit. A unit of functions called
# once per output time rather than once per solver step (COLD_UNIT_MARK) is compiled
# without optimisation: it is a large part of the text and a small part of a run's time.
UNIT_MARK = "/* e2h: translation unit */"
COLD_UNIT_MARK = "/* e2h: translation unit, not optimised */"
COLD_FLAGS = ("-O0",)


def translation_units(source: str) -> list[tuple[str, bool]]:
    """(text, cold) of each unit of ``source``, each with the common head; the source
    itself if it is not cut."""
    pieces = re.split(r"\n(/\* e2h: translation unit(?:, not optimised)? \*/)\n", source)
    if len(pieces) == 1:
        return [(source, False)]
    head = pieces[0]
    return [(head + "\n" + text, mark == COLD_UNIT_MARK)
            for mark, text in zip(pieces[1::2], pieces[2::2])]
_MAGIC = b"e2h-cache-1 "


class CompilerError(Exception):
    """No usable C compiler, or the compiler refused the source."""


def _package_version() -> str:
    return __version__


def cache_dir() -> Path:
    path = Path(os.environ.get("E2H_CACHE_DIR") or Path.home() / ".cache" / "e2h-netlist")
    path = path.expanduser().absolute()  # the compiler runs in it: relative paths would move
    path.mkdir(parents=True, exist_ok=True, mode=0o700)
    return path


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


_package_digest: str | None = None


def package_digest() -> str:
    """The package's source, and the versions of what shapes its output (sympy's read
    from its ``release.py``, not imported: a cached compile does without sympy)."""
    global _package_digest
    if _package_digest is None:
        import numpy

        h = hashlib.sha256()
        root = Path(__file__).resolve().parent
        for path in sorted(root.rglob("*.py")):
            h.update(path.relative_to(root).as_posix().encode() + b"\0")
            h.update(path.read_bytes() + b"\0")
        h.update(_sympy_release() + b"\0")
        h.update(f"{_package_version()} {numpy.__version__} {sys.version_info[:2]}".encode())
        _package_digest = h.hexdigest()
    return _package_digest


def _sympy_release() -> bytes:
    """sympy's ``release.py`` (its version), found without importing sympy."""
    spec = importlib.util.find_spec("sympy")
    if spec is None or not spec.origin:
        return b"no sympy"
    try:
        return (Path(spec.origin).parent / "release.py").read_bytes()
    except OSError:
        return b"sympy without release.py"


def _expression_text(expr: Expression | None) -> str | None:
    return None if expr is None else expr.text


def netlist_key(net: Netlist) -> str:
    """A hash of every part of the netlist that can change the derived equations."""
    description = {
        "name": net.name, "ground": net.ground, "period": _expression_text(net.period),
        "parameters": [[p.name, p.expr.text] for p in net.parameters.values()],
        "signals": [[s.name, _expression_text(s.expr), list(s.table_t), list(s.table_v),
                     s.periodic] for s in net.signals.values()],
        "elements": [[e.name, e.type, list(e.nodes),
                      [[f, x.text] for f, x in e.fields.items()]] for e in net.elements.values()],
    }
    text = json.dumps(description, separators=(",", ":"))
    return _sha256(f"{package_digest()}\n{text}".encode())


# --- checked, atomic files ----------------------------------------------------------------
def _write_atomic(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        _remove(tmp)
        raise


def _remove(path: str | Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _read_checked(path: Path) -> bytes | None:
    try:
        data = path.read_bytes()
    except OSError:
        return None
    head, sep, payload = data.partition(b"\n")
    if not sep or not head.startswith(_MAGIC) or head[len(_MAGIC):].decode("ascii", "replace") \
            != _sha256(payload):
        return None
    return payload


def _write_checked(path: Path, payload: bytes) -> None:
    _write_atomic(path, _MAGIC + _sha256(payload).encode() + b"\n" + payload)


def _cached(name: str, make: Callable[[], _T], dump: Callable[[_T], bytes],
            load: Callable[[bytes], _T]) -> _T:
    """The entry ``name``, made by ``make()`` when missing or unreadable.

    A cache that cannot be written (read-only, full) costs speed, never a result.
    """
    try:
        path = cache_dir() / name
    except OSError:
        return make()
    payload = _read_checked(path)
    if payload is not None:
        try:
            return load(payload)
        except Exception:  # noqa: BLE001 - an unreadable entry is a missing one
            pass
    value = make()
    try:
        _write_checked(path, dump(value))
    except OSError:
        pass
    return value


def _dumps(value: object) -> bytes:
    """``pickle.dumps``, sympy trees stored unevaluated (:func:`symbolic.reduce_unevaluated`):
    the program of a big circuit loads in a fraction of the time its evaluation took."""
    from . import symbolic  # a program is sympy: only what makes one pickles one

    class Pickler(pickle.Pickler):
        def reducer_override(self, obj: object):  # noqa: D102 - pickle's hook
            return symbolic.reduce_unevaluated(obj)

    out = io.BytesIO()
    Pickler(out, protocol=pickle.HIGHEST_PROTOCOL).dump(value)
    return out.getvalue()


def derived(key: str, derive: Callable[[], Program]) -> Program:
    """The program of the netlist with ``key`` (:func:`netlist_key`), derived once."""
    return _cached(f"{key}.program", derive, _dumps, pickle.loads)


def runtime(key: str, make: Callable[[], _T]) -> _T:
    """What a run needs of the program of ``key`` (:mod:`e2h_netlist.runtime`), made once;
    a plain pickle of names, numbers and text, loaded without sympy."""
    return _cached(f"{key}.runtime", make,
                   lambda rt: pickle.dumps(rt, protocol=pickle.HIGHEST_PROTOCOL), pickle.loads)


def parsed(source: str, file: str | None, parse: Callable[[], Netlist],
           files: set[str]) -> Netlist:
    """The netlist read from the YAML ``source`` (named ``file``), parsed once.

    ``files``: the set ``parse()`` fills with the real path of every file the netlist
    includes; the entry keeps their sha256 and is used only while each file still has it
    (and the key holds the directory the includes are found from)."""
    base = os.path.dirname(os.path.abspath(file)) if file else os.getcwd()
    key = _sha256(f"{package_digest()}\n{file}\n{base}\n{source}".encode())

    def dump(net: Netlist) -> bytes:
        stamps = sorted((path, _file_sha256(path)) for path in files)
        return pickle.dumps((net, stamps), protocol=pickle.HIGHEST_PROTOCOL)

    def load(payload: bytes) -> Netlist:
        net, stamps = pickle.loads(payload)
        if any(_file_sha256(path) != digest for path, digest in stamps):
            raise ValueError("a file the netlist includes has changed")  # read it again
        return net

    return _cached(f"{key}.netlist", parse, dump, load)


def _file_sha256(path: str) -> str | None:
    try:
        return _sha256(Path(path).read_bytes())
    except OSError:
        return None


def text(key: str, kind: str, generate: Callable[[], str]) -> str:
    """Text generated from the program of ``key`` (e.g. ``kind="c"``), generated once."""
    return _cached(f"{key}.{kind}", generate, str.encode, bytes.decode)


# --- the C compiler -----------------------------------------------------------------------
def compiler() -> tuple[list[str], str]:
    """The C compiler command (``$CC``, default ``cc``) and its identity, for the key.

    The identity is the resolved path and the first line of ``--version``; the version is
    remembered in the cache by the file's path, size and time, so that a cached compile
    runs no program at all.
    """
    command = shlex.split(os.environ.get("CC") or "cc")
    if not command:
        raise CompilerError("CC is empty")
    found = shutil.which(command[0])
    if found is None:
        raise CompilerError(f"no C compiler: {command[0]!r} not found (set CC to one)")
    path = os.path.realpath(found)
    st = os.stat(path)
    ident = (path, st.st_size, st.st_mtime_ns, tuple(command[1:]))

    def ask() -> str:
        try:
            run = subprocess.run([found, *command[1:], "--version"], capture_output=True,
                                 text=True, timeout=60)
        except (OSError, subprocess.SubprocessError) as exc:
            raise CompilerError(f"cannot run the C compiler {found}: {exc}") from None
        lines = (run.stdout or run.stderr).strip().splitlines()
        return lines[0] if lines else "unknown version"

    version = _cached(f"compiler-{_sha256(repr(ident).encode())}.version", ask, str.encode,
                      bytes.decode)
    return [found, *command[1:]], f"{path} ({version})"


def library_key(source: str, identity: str) -> str:
    flags = " ".join(flags_for(source))
    return _sha256("\n".join([_package_version(), identity, flags, source]).encode())


def _library_valid(path: Path) -> bool:
    try:
        expected = (path.parent / (path.name + ".sha256")).read_text().strip()
        return expected == _sha256(path.read_bytes())
    except OSError:
        return False


def shared_library(source: str, rebuild: bool = False) -> Path:
    """The shared library built from the C ``source``: from the cache, or compiled now.

    Raises :class:`CompilerError` when there is no compiler or it fails.
    """
    command, identity = compiler()
    directory = cache_dir()
    key = library_key(source, identity)
    library = directory / f"{key}.so"
    if not rebuild and _library_valid(library):
        return library
    # A fixed source name keeps the build reproducible (the name lands in the symbol table).
    source_file = directory / f"{key}.c"
    _write_atomic(source_file, source.encode())
    units = translation_units(source)
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".so")
    os.close(fd)
    objects: list[str] = []
    try:
        flags = flags_for(source)
        if len(units) == 1:
            try:
                run = subprocess.run([*command, *flags, "-o", tmp, source_file.name, "-lm"],
                                     cwd=directory, capture_output=True, text=True,
                                     timeout=COMPILE_TIMEOUT)
            except (OSError, subprocess.SubprocessError) as exc:
                raise CompilerError(f"cannot run the C compiler {command[0]}: {exc}") from None
            if run.returncode != 0:
                tail = "\n".join((run.stderr or run.stdout).strip().splitlines()[-15:])
                raise CompilerError(f"{command[0]} failed (exit {run.returncode}) on "
                                    f"{source_file}:\n{tail}")
        else:
            compile_flags = [f for f in flags if f != "-shared"]
            unit_files, jobs = [], []
            for i, (unit, cold) in enumerate(units):
                unit_file = directory / f"{key}.{i}.c"
                _write_atomic(unit_file, unit.encode())
                fd, obj = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".o")
                os.close(fd)
                objects.append(obj)
                unit_files.append(unit_file)
                level = COLD_FLAGS if cold else compile_flags[:1]
                jobs.append([*command, *level, *compile_flags[1:], "-c", "-o", obj,
                             unit_file.name])
            try:
                _run_compiler(jobs, directory, unit_files)
            finally:
                for unit_file in unit_files:
                    _remove(unit_file)
            _run_compiler([[*command, *flags, "-o", tmp, *objects, "-lm"]], directory,
                          [source_file])
        digest = _sha256(Path(tmp).read_bytes())
        # library first, then its checksum: a reader in between sees a mismatch and rebuilds
        os.replace(tmp, library)
        _write_atomic(directory / f"{key}.so.sha256", digest.encode())
    finally:
        _remove(tmp)
        for obj in objects:
            _remove(obj)
    return library


def _run_compiler(jobs: list[list[str]], directory: Path, sources: list[Path]) -> None:
    """Run the compiler commands, as many at once as there are cores; raise on a failure."""
    width = max(1, min(len(jobs), os.cpu_count() or 1))
    pending = list(zip(jobs, sources))
    running: list[tuple[subprocess.Popen, Path]] = []
    failure = None
    try:
        while pending or running:
            while pending and len(running) < width and failure is None:
                job, src = pending.pop(0)
                try:
                    running.append((subprocess.Popen(job, cwd=directory, stdout=subprocess.PIPE,
                                                     stderr=subprocess.PIPE, text=True), src))
                except OSError as exc:
                    raise CompilerError(f"cannot run the C compiler {job[0]}: {exc}") from None
            if not running:
                break
            proc, src = running.pop(0)
            try:
                out, err = proc.communicate(timeout=COMPILE_TIMEOUT)
            except subprocess.SubprocessError as exc:
                proc.kill()
                proc.communicate()
                raise CompilerError(f"cannot run the C compiler {jobs[0][0]}: {exc}") from None
            if proc.returncode != 0 and failure is None:
                tail = "\n".join((err or out).strip().splitlines()[-15:])
                failure = CompilerError(f"{jobs[0][0]} failed (exit {proc.returncode}) on "
                                        f"{directory / src.name}:\n{tail}")
    finally:
        for proc, _ in running:
            proc.kill()
            proc.communicate()
    if failure is not None:
        raise failure
