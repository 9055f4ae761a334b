"""``qc-mujoco cache info|clear``: show or empty the run cache (qc_mujoco.pipeline.cache)."""

from __future__ import annotations

from qc_mujoco.fileio.formatting import quantity
from qc_mujoco.pipeline import cache  # imported with this command only (platformdirs names its folder)


def register(add_parser) -> None:
    default = cache.default_folder()
    p = add_parser(
        description="The run cache holds one entry per run computed with caching on (qc.run(..., cache=...), "
                    "`qc-mujoco run`), keyed by a hash of everything that determines its result; a run asked "
                    "for again is read back. `info` shows the folder, its entries and their size; `clear` "
                    "removes the entries (only files named run-<key>.npz and their temporaries, never "
                    "anything else; a folder that qc-mujoco did not mark as its cache is refused).",
        epilog=f"default folder: {default} (the user's cache folder)",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION", required=True)
    for name, text, func in (("info", "the cache folder, its entries and their total size", info),
                             ("clear", "remove every entry of the cache", clear)):
        a = actions.add_parser(name, help=text, description=f"{text[0].upper()}{text[1:]}.")
        a.add_argument("--cache", metavar="DIR", help=f"the cache folder [default: {default}]")
        a.set_defaults(func=func)


def info(args) -> int:
    got = cache.info(args.cache)
    print(f"cache: {got.folder}")
    if not got.is_cache:
        print("entries: 0 (no cache there yet)")
        return 0
    print(f"entries: {got.entries}, {quantity(got.total_bytes / 1e6, 'MB')} ({got.total_bytes} bytes)")
    if got.temporaries:
        print(f"being written or left by a killed writer: {got.temporaries} temporary file(s) "
              f"(`qc-mujoco cache clear` removes them)")
    return 0


def clear(args) -> int:
    got = cache.clear(args.cache)
    extra = f" and {got.temporaries} temporary file(s)" if got.temporaries else ""
    size = quantity(got.total_bytes / 1e6, "MB")
    print(f"cache: {got.folder}: " + (f"removed {got.entries} entries, {size}{extra}" if got.is_cache
                                      else "nothing to clear (no cache there yet)"))
    return 0
