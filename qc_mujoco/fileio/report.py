"""Report folders (``validate``, ``paper``, sweeps): Markdown, PNG figures and a JSON file of
every figure's data, put in place only when complete, never over anything but such a report."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from qc_mujoco.fileio import files
from qc_mujoco.errors import QcError
from qc_mujoco.fileio.files import os_reason
from qc_mujoco.fileio.formatting import fmt
from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.fileio.resources import existing_folder

__all__ = ["ENGINE_STYLE", "MANIFEST", "MARKER", "REFERENCE_STYLE", "Report", "VEHICLE_COLORS", "VEHICLE_LABELS",
           "check_out_dir"]

# One look for every figure: ICE and EV in these colours, engine and reference in these styles.
VEHICLE_COLORS = {"ice": "#1f77b4", "ev": "#d62728"}
VEHICLE_LABELS = {"ice": "ICE", "ev": "EV (in-wheel motor)"}
ENGINE_STYLE = {"linestyle": "-", "linewidth": 1.6}
REFERENCE_STYLE = {"linestyle": "--", "linewidth": 1.2, "color": "k"}
SAVEFIG = {"dpi": 110, "bbox_inches": "tight", "metadata": {"Software": None}}  # no version stamp: same bytes


class Report:
    """A report folder assembled in a temporary folder beside ``out_dir``, moved into place by
    :meth:`finish` (``with Report(out, "Validation") as rep: rep.text(...); rep.figure(...)``);
    should the work fail first (an exception, Ctrl-C, SIGTERM), ``out_dir`` is left as it was.
    ``out_dir`` (new, empty, or a report whose MANIFEST lists all it holds) is checked at the start
    and again before the swap: files added meanwhile are never lost (the new report is then kept
    beside it). ``cache``: the run cache for its figures, ``workers``: the processes that draw its
    new ones (analyses.figures; None: one per core)."""

    def __init__(self, out_dir: str | os.PathLike, title: str, *, cache=False, workers: int | None = None):
        self.out_dir, self.cache, self.workers = check_out_dir(out_dir), cache, workers
        parent = self.out_dir.parent
        with self._writing():
            parent.mkdir(parents=True, exist_ok=True)
            self._tmp = Path(tempfile.mkdtemp(prefix=f".{self.out_dir.name}.", suffix=".part", dir=parent))
            os.chmod(self._tmp, files.folder_mode())  # mkdtemp makes it 0700
        self._sigterm = contextlib.ExitStack()  # SIGTERM cleans up as Ctrl-C while open; close() restores
        self._sigterm.enter_context(files.terminate_as_interrupt())
        self._lines, self._data, self._done = [f"# {title}", ""], {}, False
        self._hooks: dict = {}  # name -> callable, called in order first by finish() (:meth:`hook`)

    def __enter__(self) -> "Report":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None and not self._done:
                self.finish()
        finally:
            if not self._done:
                shutil.rmtree(self._tmp, ignore_errors=True)
            self._sigterm.close()

    def text(self, markdown: str) -> None:
        self._lines += [markdown.rstrip(), ""]

    def table(self, header: list[str], rows: list[list]) -> None:
        self._lines += ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        cells = ([fmt(v, ".4g") if isinstance(v, float) else str(v) for v in row] for row in rows)
        self._lines += ["| " + " | ".join(row) + " |" for row in cells] + [""]

    def data(self, key: str, value) -> None:
        self._data[key] = to_json(value)

    def figure(self, name: str, fig, *, data=None, caption: str = "") -> Path:
        """A matplotlib figure or PNG bytes as <name>.png, ``data`` under data.json[name]."""
        path = self._tmp / f"{name}.png"
        with self._writing():
            if isinstance(fig, bytes):
                path.write_bytes(fig)
            else:
                import matplotlib.pyplot as plt

                try:
                    fig.savefig(path, **SAVEFIG)
                finally:
                    plt.close(fig)
        return self.figure_slot(name, data=data, caption=caption)

    def figure_slot(self, name: str, *, data=None, caption: str = "") -> Path:
        """<name>.png in the report's text here, its bytes given later by :meth:`fill` (before
        :meth:`finish`, e.g. from a :meth:`hook`): figures drawn together, after the text."""
        if data is not None:
            self.data(name, data)
        self._lines += [f"![{caption or name}]({name}.png)", ""]
        if caption:
            self._lines += [f"*{caption}*", ""]
        return self.out_dir / f"{name}.png"

    def fill(self, name: str, png: bytes) -> None:
        """The bytes of the figure placed by :meth:`figure_slot`."""
        with self._writing():
            (self._tmp / f"{name}.png").write_bytes(png)

    def hook(self, name: str, factory):
        """The callable registered as ``name`` (made by ``factory()`` the first time); finish()
        calls each first, in the order registered."""
        if name not in self._hooks:
            self._hooks[name] = factory()
        return self._hooks[name]

    @contextlib.contextmanager
    def _writing(self):
        try:  # a full disk: one line, and __exit__ removes the temporary
            yield
        except OSError as exc:
            raise QcError(f"cannot write the report to {self.out_dir}: {os_reason(exc)}") from None

    def finish(self) -> Path:
        """Run the hooks, write report.md, data.json and the manifest, and put the folder in place."""
        for hook in list(self._hooks.values()):
            hook()
        self._hooks.clear()
        with self._writing():
            data = json.dumps(self._data, indent=1, allow_nan=False)
            for name, text in ((MARKER, "\n".join(self._lines)), ("data.json", data)):
                (self._tmp / name).write_text(text + "\n", encoding="utf-8")
            manifest = {"written_by": "qc-mujoco", "files": sorted(p.name for p in self._tmp.iterdir())}
            (self._tmp / MANIFEST).write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
        try:
            _check_replaceable(self.out_dir)  # again: files may have appeared while the work ran
        except QcError as exc:
            kept = _free_sibling(self.out_dir, "new")
            try:
                self._tmp.rename(kept)
            except OSError as move:
                raise QcError(f"{exc}; the new report could not be kept: {os_reason(move)}") from None
            self._done = True
            raise QcError(f"{exc}; the new report is in {kept}") from None
        try:
            if self.out_dir.exists():
                old = _free_sibling(self.out_dir, "old", hidden=True)
                self.out_dir.rename(old)  # a name nothing had: no sibling is overwritten
                try:
                    self._tmp.rename(self.out_dir)
                except OSError:
                    old.rename(self.out_dir)  # the old report back where it was
                    raise
                shutil.rmtree(old, ignore_errors=True)  # the old report, moved aside by this call
            else:
                self._tmp.rename(self.out_dir)
        except OSError as exc:
            raise QcError(f"cannot put the report in place at {self.out_dir}: {os_reason(exc)}") from None
        self._done = True
        self._sigterm.close()
        return self.out_dir / MARKER


MARKER = "report.md"  # every report holds it
MANIFEST = ".qc-mujoco-manifest.json"  # the files a report folder holds, as this module wrote them


def _free_sibling(path: Path, tag: str, *, hidden: bool = False) -> Path:
    """A name beside ``path`` that nothing has: ``NAME.TAG-<pid>-<n>`` (``.NAME...`` hidden)."""
    for k in range(1, 10_000):
        candidate = path.with_name(f"{'.' if hidden else ''}{path.name}.{tag}-{os.getpid()}-{k}")
        if not os.path.lexists(candidate):
            return candidate
    raise QcError(f"cannot find a free name beside {path}")


def _check_replaceable(path: Path) -> None:
    """QcError unless ``path`` is absent, empty, or a report holding exactly the regular files its
    manifest lists."""
    if os.path.islink(path):
        raise QcError(f"refusing to replace {path}: it is a symbolic link; give a new folder")
    if not path.exists():
        return
    if not path.is_dir():
        raise QcError(f"cannot write the report to {path}: it is a file")
    present = sorted(p.name for p in path.iterdir())
    if not present:
        return
    try:  # the names the manifest lists, where it is ours
        manifest = json.loads((path / MANIFEST).read_text(encoding="utf-8"))
        listed = manifest["files"] if manifest.get("written_by") == "qc-mujoco" else None
    except (OSError, ValueError, AttributeError, KeyError, TypeError):  # not JSON, not an object
        listed = None
    if not isinstance(listed, list) or MARKER not in present:
        raise QcError(f"refusing to replace {path}: it is not empty and holds no {MARKER} with a {MANIFEST} "
                      f"from an earlier report; give a new or empty folder")
    extra = sorted(set(present) - {n for n in listed if isinstance(n, str)} - {MANIFEST})
    odd = [n for n in present if n not in extra and ((path / n).is_symlink() or not (path / n).is_file())]
    if extra or odd:
        names = ", ".join(extra + odd)
        raise QcError(f"refusing to replace {path}: it holds files the earlier report did not write ({names}); "
                      f"move them or give another folder")


def check_out_dir(out_dir: str | os.PathLike) -> Path:
    """The absolute report folder for ``out_dir``, checked before any work: new, empty or a report,
    not the working folder or above it, names short enough, a file creatable where it goes."""
    try:
        path = Path(os.path.abspath(out_dir))
    except OSError as exc:  # the working folder is gone
        raise QcError(f"cannot write the report to {_short(out_dir)}: {os_reason(exc)}") from None
    try:
        _check_name_lengths(path)
        cwd, resolved = Path.cwd().resolve(), path.resolve()
        if resolved == cwd or resolved in cwd.parents:
            raise QcError(f"refusing to write a report over {path}: it is the working folder or above it; "
                          f"give a new folder such as out/report")
        _check_replaceable(path)
        for parent in path.parents:
            if parent.exists():
                if not parent.is_dir():
                    raise QcError(f"cannot write the report to {path}: {parent} is a file")
                # A file created here: a read-only folder, /proc, a full inode table fail now.
                files.probe_folder(parent, what=f"the report {_short(path)}", create=False)
                break
    except OSError as exc:
        raise QcError(f"cannot write the report to {_short(path)}: {os_reason(exc)}") from None
    return path


# The longest name written beside a report folder NAME: ".NAME.old-<pid>-<n>" (a pid at most 7
# digits on Linux, n at most 4: 18 bytes) and mkdtemp's ".NAME.<8 characters>.part", rounded up.
SIBLING_EXTRA_BYTES = 24
NAME_MAX_DEFAULT, PATH_MAX_DEFAULT = 255, 4096  # Linux's, where the file system does not say
LONGEST_FILE = "/.qc-mujoco-manifest.json"  # the longest name a report holds but its figures'


def _pathconf(path: Path, name: str, default: int) -> int:
    try:
        return int(os.pathconf(existing_folder(path), name))
    except (OSError, ValueError, AttributeError):
        return default


def _check_name_lengths(path: Path) -> None:
    name_max = _pathconf(path, "PC_NAME_MAX", NAME_MAX_DEFAULT)  # [bytes] where it would go
    path_max = _pathconf(path, "PC_PATH_MAX", PATH_MAX_DEFAULT)
    for part in path.parts[1:]:
        if len(os.fsencode(part)) > name_max:
            raise QcError(f"cannot write the report to {_short(path)}: the name {_short(part)} is "
                          f"{len(os.fsencode(part))} bytes long, over the {name_max} bytes a file name may "
                          f"have here")
    size = len(os.fsencode(path.name))
    if size + SIBLING_EXTRA_BYTES > name_max:
        raise QcError(f"cannot write the report to {_short(path)}: its name is {size} bytes long; a report "
                      f"folder's name may have at most {name_max - SIBLING_EXTRA_BYTES} here (the report is "
                      f"assembled beside it under a longer temporary name)")
    size, room = len(os.fsencode(str(path))), path_max - SIBLING_EXTRA_BYTES - len(LONGEST_FILE)
    if size > room:
        raise QcError(f"cannot write the report to {_short(path)}: the path is {size} bytes long, over the "
                      f"{room} a report folder's path may have here")


SHORT_CHARS = 60  # names longer than this are cut in messages (a 4 kB path in one line reads badly)


def _short(path) -> str:
    """``path`` for a message: up to SHORT_CHARS characters, else its ends around "..."."""
    text = os.fsdecode(path) if isinstance(path, bytes) else str(path)
    if len(text) <= SHORT_CHARS:
        return text
    keep = SHORT_CHARS // 2
    return f"{text[:keep]}...{text[-keep:]} ({len(text)} characters)"

