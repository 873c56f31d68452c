"""Replace a generated block of a markdown page: the lines between ``<!-- NAME: begin ... -->``
and ``<!-- NAME: end -->`` (the markers stay)."""

from __future__ import annotations

import argparse
from pathlib import Path


def replace_block(path: Path, name: str, text: str) -> None:
    """Write ``text`` between the ``name`` markers of the page at ``path``; a page without them
    is an error naming the page and the marker."""
    doc = Path(path).read_text(encoding="utf-8")
    start, stop = f"<!-- {name}: begin", f"<!-- {name}: end -->"
    if start not in doc or stop not in doc:
        raise SystemExit(f"{path}: no '{start} ... -->' / '{stop}' markers")
    begin = doc.index("\n", doc.index(start)) + 1
    end = doc.index(stop)
    Path(path).write_text(doc[:begin] + text.rstrip("\n") + "\n" + doc[end:], encoding="utf-8")


def block_main(argv, description: str, name: str, lines) -> int:
    """The command line of a script that writes one block: print ``lines()`` (a list of lines),
    and with ``--update-doc PAGE`` also write them between the ``name`` markers of PAGE."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--update-doc", type=Path, default=None,
                    help=f"a markdown page with the '{name}' markers to write the block into")
    args = ap.parse_args(argv)
    text = "\n".join(lines())
    print(text)
    if args.update_doc is not None:
        replace_block(args.update_doc, name, text)
    return 0
