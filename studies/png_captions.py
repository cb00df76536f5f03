"""A figure's caption on a report page: the one sentence its study gives, else the title stored in the PNG.

:func:`studies.figures.save` writes each figure's title into the PNG's "Title" text chunk, so a page can
caption a figure whose study gave no sentence with what the figure itself says, never with its file name.
"""
from __future__ import annotations

import struct
import zlib
from pathlib import Path


def caption_of(path: Path, captions: dict | None = None) -> str:
    """A figure's caption: ``captions[name]`` where given, else the title stored in its PNG ("Title" text chunk,
    written by :func:`studies.figures.save`) as a sentence, else its name in words."""
    given = (captions or {}).get(path.name)
    if given:
        return given
    title = png_text(path).get("Title", "") if path.is_file() else ""
    if not title:
        return path.stem.replace("_", " ").capitalize() + "."
    return title[0].upper() + title[1:] + ("" if title.endswith(".") else ".")


def png_text(path: Path) -> dict:
    """The text chunks (tEXt, zTXt, iTXt) of a PNG file: keyword -> text (empty for another format)."""
    data = Path(path).read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return {}
    found, i = {}, 8
    while i + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[i:i + 8])
        chunk = data[i + 8:i + 8 + length]
        if kind in (b"tEXt", b"zTXt", b"iTXt"):
            key, _, rest = chunk.partition(b"\0")
            if kind == b"tEXt":
                text = rest.decode("latin-1")
            elif kind == b"zTXt":
                text = zlib.decompress(rest[1:]).decode("latin-1")
            else:  # iTXt: compression flag, method, language and translated keyword, then the text
                flag, body = rest[0], rest[2:].split(b"\0", 2)[-1]
                text = (zlib.decompress(body) if flag else body).decode("utf-8")
            found[key.decode("latin-1")] = text
        if kind == b"IEND":
            break
        i += 12 + length
    return found
