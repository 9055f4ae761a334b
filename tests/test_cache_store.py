"""The run cache's folder: bad entries ignored and rewritten, reading never runs code,
concurrent writers, and ``qc-mujoco cache info|clear`` touching only the cache's own files."""

import dataclasses
import io
import json
import os
import subprocess
import sys
import textwrap
import zipfile

import numpy as np
import pytest

import qc_mujoco as qc
from qc_mujoco import cli
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.pipeline import cache, codec

SHORT = dict(duration=0.2)  # a kinematic road step: 200 steps, a few milliseconds


def _prepared(**options):
    sc = scenarios.make("road_step", **dict(SHORT, **options))
    return sc, runner.prepare("ice", sc)


@pytest.fixture(scope="module")
def run_and_key():
    sc, prepared = _prepared()
    return runner.execute("ice", sc, prepared), cache.run_key("ice", sc, prepared)


def _entry_bytes(result, key, **header_changes) -> bytes:
    header = {"key": key, "grading_version": cache.GRADING_VERSION, "qc_mujoco": qc.__version__}
    return codec.pack(*codec.encode(result), header=dict(header, **header_changes))


class _Evil:
    """Pickling this runs code on load: a cache read must never do that."""

    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _bad_entries(result, key, tmp_path) -> dict:
    good = _entry_bytes(result, key)
    pickled = io.BytesIO()
    np.savez(pickled, structure=np.frombuffer(json.dumps({"format": codec.FORMAT}).encode(), np.uint8),
             a0=np.array([_Evil(str(tmp_path / "ran"))], dtype=object))
    structure, arrays = codec.encode(result)
    header = {"key": key, "grading_version": cache.GRADING_VERSION, "qc_mujoco": qc.__version__}
    unknown = codec.pack(dict(structure, **{"$dataclass": "qc_mujoco.pipeline.runner.Stranger"}), arrays, header=header)
    missing = codec.pack(structure, arrays[:-1], header=header)
    # A bit flipped inside the largest array's bytes (not in a zip header field that readers
    # ignore, such as a local header's copy of the sizes: the data would still be whole).
    info = max(zipfile.ZipFile(io.BytesIO(good)).infolist(), key=lambda i: i.compress_size)
    middle = info.header_offset + 30 + len(info.filename.encode()) + len(info.extra) + info.compress_size // 2
    return {
        "truncated": good[:middle],
        "a flipped bit": good[:middle] + bytes([good[middle] ^ 1]) + good[middle + 1:],
        "empty": b"",
        "not a zip": b"hello\n" * 100,
        "another format": _entry_bytes(result, key, format=codec.FORMAT + 1),
        "another key": _entry_bytes(result, "0" * 64),
        "another grading version": _entry_bytes(result, key, grading_version=cache.GRADING_VERSION + 1),
        "unknown type": unknown,
        "an array missing": missing,
        "pickled object array": pickled.getvalue(),
    }


def test_bad_entries_are_ignored_recomputed_and_rewritten(run_and_key, tmp_path):
    result, key = run_and_key
    store = cache.open_cache(tmp_path / "c")
    bad = _bad_entries(result, key, tmp_path)
    assert len(set(bad.values())) == len(bad)
    for name, data in bad.items():
        store.path(key).write_bytes(data)
        assert store.get(key) is None, name
        again = qc.run("ice", "road_step", cache=store.folder, **SHORT)  # computed, stored anew
        assert not again.cached, name
        assert store.get(key) is not None, name
    assert not (tmp_path / "ran").exists()  # the pickled object was never loaded


def test_a_folder_in_place_of_an_entry_is_a_miss_and_stays(run_and_key, tmp_path):
    result, key = run_and_key
    store = cache.open_cache(tmp_path)
    store.path(key).mkdir()
    assert store.get(key) is None
    store.put(key, result)  # cannot replace a folder: not stored, and no error
    assert store.path(key).is_dir()


def test_a_failed_write_leaves_the_run_as_it_is(run_and_key, tmp_path):
    result, key = run_and_key
    store = cache.open_cache(tmp_path / "c")
    (tmp_path / "c" / cache.MARKER).unlink()
    (tmp_path / "c").rmdir()  # the folder gone after it was opened
    assert store.put(key, result) is result
    assert not (tmp_path / "c").exists()


WRITER = textwrap.dedent("""
    import os, sys, time
    from qc_mujoco.pipeline import runner
    from qc_mujoco.scenario import scenarios
    from qc_mujoco.pipeline import cache
    folder, go = sys.argv[1], sys.argv[2]
    sc = scenarios.make("road_step", duration=0.2)
    prepared = runner.prepare("ice", sc)
    key = cache.run_key("ice", sc, prepared)
    result = runner.execute("ice", sc, prepared)
    store = cache.open_cache(folder)
    deadline = time.monotonic() + 60
    while not os.path.exists(go) and time.monotonic() < deadline:
        time.sleep(0.005)
    for _ in range(40):
        store.put(key, result)
        got = store.get(key)  # whatever the other writer is doing: a whole entry
        assert got is not None and got.cached
    print(key)
""")


def test_two_processes_writing_the_same_key(tmp_path):
    folder, go = tmp_path / "c", tmp_path / "go"
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(folder), str(go)], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    go.touch()
    outs = [p.communicate(timeout=180) for p in procs]
    for p, (out, err) in zip(procs, outs):
        assert p.returncode == 0, err
    keys = {out.strip() for out, _ in outs}
    assert len(keys) == 1
    names = sorted(os.listdir(folder))
    assert names == sorted([cache.MARKER, f"run-{keys.pop()}.npz"])  # no temporaries, no lock files


def test_clear_removes_only_the_cache_entries(run_and_key, tmp_path):
    result, key = run_and_key
    store = cache.open_cache(tmp_path)
    store.put(key, result)
    other_key = "f" * 64
    store.put(other_key, result)
    leftover = tmp_path / f".run-{key}.npz.12345-0123abcd.part"  # a temporary of a killed writer
    leftover.write_bytes(b"x")
    mine = {"notes.txt": b"mine", "run-1234.npz": b"not a key", f"run-{key}.npz.bak": b"a copy"}
    for name, data in mine.items():
        (tmp_path / name).write_bytes(data)
    (tmp_path / f"run-{'e' * 64}.npz").mkdir()  # a folder by an entry's name is not an entry
    sizes = os.path.getsize(store.path(key)) + os.path.getsize(store.path(other_key))
    got = cache.clear(tmp_path)
    assert (got.entries, got.total_bytes, got.temporaries) == (2, sizes, 1)
    assert {n: (tmp_path / n).read_bytes() for n in mine} == mine
    assert (tmp_path / f"run-{'e' * 64}.npz").is_dir() and (tmp_path / cache.MARKER).is_file()
    assert not store.path(key).exists() and not leftover.exists()


def _cli(capsys, *argv) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_info_shows_the_folder_entries_and_size(run_and_key, tmp_path, capsys):
    result, key = run_and_key
    store = cache.open_cache(tmp_path)
    store.put(key, result)
    store.put("a" * 64, result)
    size = sum(os.path.getsize(p) for p in tmp_path.glob("run-*.npz"))
    code, out, _ = _cli(capsys, "cache", "info", "--cache", str(tmp_path))
    assert code == 0
    assert out.splitlines() == [f"cache: {tmp_path}", f"entries: 2, {size / 1e6:.3g} MB ({size} bytes)"]
    code, out, _ = _cli(capsys, "cache", "clear", "--cache", str(tmp_path))
    assert code == 0 and out.strip() == f"cache: {tmp_path}: removed 2 entries, {size / 1e6:.3g} MB"
    code, out, _ = _cli(capsys, "cache", "info", "--cache", str(tmp_path))
    assert out.splitlines()[1] == "entries: 0, 0 MB (0 bytes)"


def test_a_folder_without_a_cache(tmp_path, capsys):
    code, out, _ = _cli(capsys, "cache", "info", "--cache", str(tmp_path / "none"))
    assert code == 0 and out.splitlines()[1] == "entries: 0 (no cache there yet)"
    code, out, _ = _cli(capsys, "cache", "clear", "--cache", str(tmp_path / "none"))
    assert code == 0 and "nothing to clear" in out
    assert not (tmp_path / "none").exists()


@pytest.mark.parametrize("kind", ["other files", "another program's tag", "a file"])
def test_info_and_clear_refuse_what_is_not_a_cache(tmp_path, capsys, kind):
    target = tmp_path / "target"
    if kind == "a file":
        target.write_text("mine\n")
        match = "is a file, not a folder"
    else:
        target.mkdir()
        (target / f"run-{'a' * 64}.npz").write_text("mine\n")  # named like an entry, yet not the cache's
        if kind == "another program's tag":
            (target / cache.MARKER).write_text("Signature: 8a477f597d28d172789f06886806bc55\n# pip\n")
            match = "is another program's cache"
        else:
            match = "is not a qc-mujoco cache .* nothing in it is touched"
    before = {p: p.read_bytes() for p in [target, *tmp_path.rglob("*")] if p.is_file()}
    for action in ("info", "clear"):
        code, out, err = _cli(capsys, "cache", action, "--cache", str(target))
        assert code == 2 and out == ""
        assert len(err.splitlines()) == 1 and err.startswith("qc-mujoco cache: error: ")
        assert __import__("re").search(match, err), err
    assert {p: p.read_bytes() for p in before} == before
    with pytest.raises(qc.QcError, match=match.split(" .*")[0]):
        cache.open_cache(target)


def test_the_cli_stand_in_help_is_the_modules_own():
    # `qc-mujoco --help` lists the commands from stand-ins (no command module imported): the same
    # listing, the cache command's line included, as the parser with every module's own options.
    listing = cli.build_parser(stand_ins=True).format_help()
    assert listing == cli.build_parser().format_help()
    assert cli.SUBCOMMANDS["cache"].split(":")[0] in " ".join(listing.split())


def test_put_refuses_what_is_not_a_run_result(tmp_path):
    with pytest.raises(TypeError, match="takes a RunResult"):
        cache.open_cache(tmp_path).put("0" * 64, {"verdict": "pass"})
    with pytest.raises(ValueError, match="64 lowercase hex digits"):
        cache.open_cache(tmp_path).get("../../etc/passwd")


def test_codec_refuses_types_it_cannot_rebuild():
    @dataclasses.dataclass(frozen=True)
    class Stranger:
        x: float

    with pytest.raises(TypeError, match="cannot store a .*Stranger"):
        codec.encode({"a": Stranger(1.0)})
    with pytest.raises(TypeError, match="dtype object"):
        codec.encode(np.array([None], dtype=object))
    value = {"t": (1, 2.5, float("nan"), float("inf"), None, "s", True), 3: [np.float32(1.5), np.int64(7)],
             "a": np.arange(3)}
    back = codec.loads(codec.pack(*codec.encode(value), header={}), header={})
    assert list(back) == ["t", 3, "a"] and back["t"][:2] == (1, 2.5) and back["t"][4:] == (None, "s", True)
    assert np.isnan(back["t"][2]) and back["t"][3] == float("inf")
    assert type(back[3][0]) is np.float32 and type(back[3][1]) is np.int64 and back[3] == [1.5, 7]
    assert back["a"].dtype == np.arange(3).dtype and list(back["a"]) == [0, 1, 2]
    assert zipfile.is_zipfile(io.BytesIO(codec.pack(*codec.encode(value), header={})))


def test_an_entry_is_not_fsynced_other_files_are(run_and_key, tmp_path, monkeypatch):
    """An entry's reader checks it (the torn ones of _bad_entries are misses), so the cache saves the
    fsync; the same atomic write of anything else still makes it."""
    result, key = run_and_key
    store, synced = cache.open_cache(tmp_path / "c"), []  # its marker written (and fsynced)
    monkeypatch.setattr(os, "fsync", synced.append)
    assert store.store(key, result) and synced == [] and store.get(key) is not None
    from qc_mujoco.fileio import files

    with files.atomic_file(tmp_path / "other.bin", what="file") as out:
        out.write(b"x")
    assert len(synced) == 1
