"""The decompressible start of an MCAP chunk cut short by the end of the file.

A zstd or lz4 frame decompresses as a stream: the bytes of a cut chunk up to the cut give
the start of its records, of which the complete ones can be kept
(:mod:`hopperid.ingest.recover`). The chunk's CRC covers the whole chunk, so they cannot
be verified.
"""

from __future__ import annotations

import importlib
import struct
from types import ModuleType

#: Chunk compression -> the module that decompresses it (declared in pyproject.toml).
CODECS = {"zstd": "zstandard", "lz4": "lz4.frame"}


def codec(compression: str) -> ModuleType:
    """The decompressor module of ``compression`` (``"zstd"`` or ``"lz4"``).

    Raises
    ------
    ImportError
        The package is not installed: an environment fault, never reported as damage.
    """
    name = CODECS[compression]
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        package = name.split(".")[0]
        raise ImportError(f"{compression} MCAP chunks need the {package} package "
                          f"(pip install {package}): {exc}") from exc


def inflate_prefix(compression: str, raw: bytes) -> bytes:
    """As much of a cut compressed stream as can be decompressed.

    Raises
    ------
    ValueError
        An unsupported compression; the decompressors' own errors pass through.
    ImportError
        The decompressor's package is missing (:func:`codec`).
    """
    if compression == "zstd":
        return codec("zstd").ZstdDecompressor().decompressobj().decompress(raw)
    if compression == "lz4":
        return codec("lz4").LZ4FrameDecompressor().decompress(raw)
    if compression == "":
        return raw
    raise ValueError(f"unsupported chunk compression {compression!r}")


def cut_chunk_data(body: bytes) -> bytes:
    """The decompressed start of a chunk record's body (everything after its 9-byte header).

    Layout: message start/end time, uncompressed size (u64 each), CRC (u32), compression
    (u32 length + string), records (u64 length + bytes, here cut short).
    """
    (clen,) = struct.unpack_from("<I", body, 28)
    compression = body[32: 32 + clen].decode("utf-8")
    return inflate_prefix(compression, body[40 + clen:])
