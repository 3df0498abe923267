"""A read-only view of an HDF5 file as it stands after a crash, for reading what survived.

Two things stop HDF5 from opening such a file, and this view undoes both without touching the file: a file cut
short (a node died mid-write, a copy cut short, a full disk) is shorter than the end its superblock records, and a
file whose writer was killed while it held the file open (superblock versions 2 and 3) keeps its "open for writing"
consistency flags set. The view reads the missing tail as zeros and presents the superblock with its flags
cleared and its checksum recomputed (what `h5clear -s` does on disk). A chunk that lies in the zeroed tail is
recognised by its address (`intact_bytes`); per-chunk Fletcher32 checksums catch damage inside the file.

Superblock layout: HDF5 File Format Specification 3.0, section II.A; checksum: Bob Jenkins' lookup3 `hashlittle`,
which HDF5 uses for all its metadata checksums (H5checksum.c, H5_checksum_lookup3).
"""
from __future__ import annotations

import io
import os
from pathlib import Path

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
MASK32 = 0xFFFFFFFF
CONSISTENCY_FLAGS_OFFSET = 11  # byte of the file consistency flags in superblock versions 2 and 3


def _rot(x: int, k: int) -> int:
    return ((x << k) | (x >> (32 - k))) & MASK32


def _mix(a: int, b: int, c: int) -> tuple[int, int, int]:
    """lookup3's mix(): three rounds of subtract, rotate-xor, add on each of the three words."""
    for shift_a, shift_b, shift_c in ((4, 6, 8), (16, 19, 4)):
        a = ((a - c) & MASK32) ^ _rot(c, shift_a)
        c = (c + b) & MASK32
        b = ((b - a) & MASK32) ^ _rot(a, shift_b)
        a = (a + c) & MASK32
        c = ((c - b) & MASK32) ^ _rot(b, shift_c)
        b = (b + a) & MASK32
    return a, b, c


def _final(a: int, b: int, c: int) -> int:
    """lookup3's final(): the last avalanche of the three words; returns c."""
    for shift_c, shift_a, shift_b in ((14, 11, 25), (16, 4, 14)):
        c = (c ^ b) - _rot(b, shift_c) & MASK32
        a = (a ^ c) - _rot(c, shift_a) & MASK32
        b = (b ^ a) - _rot(a, shift_b) & MASK32
    return (c ^ b) - _rot(b, 24) & MASK32


def lookup3(data: bytes, initval: int = 0) -> int:
    """Bob Jenkins' lookup3 hashlittle of `data` (HDF5's metadata checksum), an unsigned 32-bit integer."""
    length = len(data)
    a = b = c = (0xDEADBEEF + length + initval) & MASK32
    pos = 0
    while length - pos > 12:
        words = [int.from_bytes(data[pos + 4 * i:pos + 4 * i + 4], "little") for i in range(3)]
        a, b, c = _mix((a + words[0]) & MASK32, (b + words[1]) & MASK32, (c + words[2]) & MASK32)
        pos += 12
    if length == pos:
        return c
    tail = data[pos:].ljust(12, b"\0")
    words = [int.from_bytes(tail[4 * i:4 * i + 4], "little") for i in range(3)]
    return _final((a + words[0]) & MASK32, (b + words[1]) & MASK32, (c + words[2]) & MASK32)


class Superblock:
    """What the superblock at byte 0 of an HDF5 file records: version, end-of-file address (bytes) and, for
    versions 2 and 3, the consistency flags and the superblock's length with its checksum."""

    def __init__(self, head: bytes):
        if len(head) < 16 or not head.startswith(HDF5_SIGNATURE):
            raise ValueError("no HDF5 superblock at byte 0")
        self.version = head[8]
        if self.version in (0, 1):
            offset_size, first = head[13], 24 if self.version == 0 else 28
            self.flags, self.length = 0, None
        elif self.version in (2, 3):
            offset_size, first = head[9], 12
            self.flags = head[CONSISTENCY_FLAGS_OFFSET]
            self.length = first + 4 * offset_size + 4  # base, extension, end of file, root; then the checksum
        else:
            raise ValueError(f"unknown HDF5 superblock version {self.version}")
        start = first + 2 * offset_size
        if offset_size not in (2, 4, 8) or len(head) < start + offset_size:
            raise ValueError("HDF5 superblock cut short")
        self.end_of_file = int.from_bytes(head[start:start + offset_size], "little")
        self.head = head

    def cleared(self) -> bytes:
        """The superblock bytes with the consistency flags cleared and the checksum recomputed."""
        if self.length is None or not self.flags:
            return self.head[:self.length or len(self.head)]
        body = bytearray(self.head[:self.length - 4])
        body[CONSISTENCY_FLAGS_OFFSET] = 0
        return bytes(body) + lookup3(bytes(body)).to_bytes(4, "little")


def read_superblock(path: Path) -> Superblock | None:
    """The superblock of `path`, or None if it has none at byte 0 (not HDF5, empty, or cut within it)."""
    with open(path, "rb") as handle:
        head = handle.read(96)
    try:
        return Superblock(head)
    except ValueError:
        return None


def needs_salvage(path: Path) -> bool:
    """True if plain HDF5 would refuse `path` for a crash's reasons: cut short, or left marked open for writing."""
    block = read_superblock(path)
    return block is not None and (block.flags != 0 or os.path.getsize(path) < block.end_of_file)


class SalvagedFile(io.RawIOBase):
    """`path` read-only as HDF5 expects it (h5py.File(SalvagedFile(path))): cleared consistency flags, and zeros
    from the cut (`intact_bytes`, the file's length) to the end of file its superblock records."""

    def __init__(self, path: Path):
        super().__init__()
        self._file = open(path, "rb")
        self.intact_bytes = os.fstat(self._file.fileno()).st_size
        block = read_superblock(path)
        if block is None:
            self._file.close()
            raise OSError(f"{path}: not an HDF5 file (no superblock at byte 0)")
        self._head = block.cleared()
        self._length = max(self.intact_bytes, block.end_of_file)
        self._pos = 0

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return True

    def tell(self) -> int:
        return self._pos

    def seek(self, offset: int, whence: int = io.SEEK_SET) -> int:
        base = {io.SEEK_SET: 0, io.SEEK_CUR: self._pos, io.SEEK_END: self._length}[whence]
        self._pos = base + offset
        return self._pos

    def readinto(self, buffer) -> int:
        view = memoryview(buffer).cast("B")
        want = max(0, min(len(view), self._length - self._pos))
        self._file.seek(self._pos)
        got = self._file.readinto(view[:want]) if self._pos < self.intact_bytes else 0
        view[got:want] = bytes(want - got)  # the lost tail reads as zeros
        if self._pos < len(self._head):  # the cleared superblock over the stored one
            end = min(len(self._head), self._pos + want)
            view[:end - self._pos] = self._head[self._pos:end]
        self._pos += want
        return want

    def close(self) -> None:
        self._file.close()
        super().close()
