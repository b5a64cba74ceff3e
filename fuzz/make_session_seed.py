#!/usr/bin/env python3
"""Writes the session target's binary seeds (fuzz/corpus/session/frames_*.bin): a frames.bin of
two 8x4 YUYV stereo records laid out as capture/session_record.h describes (CRC-32C computed
here), and the same file with its second record cut short. Run from the repository root."""
import struct

def crc32c(data: bytes) -> int:
    # Bitwise CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as capture/crc32c.cpp.
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF

def record(seq: int, t_ns: int) -> bytes:
    w, h = 8, 4
    stride = w * 2
    left = bytes((seq * 7 + i) & 0xFF for i in range(stride * h))
    right = bytes((seq * 13 + 3 * i) & 0xFF for i in range(stride * h))
    head = struct.pack('<IHHQ', 0x52464346, 1, 96, seq)
    for cam_seq, img in ((seq, left), (seq, right)):
        head += struct.pack('<qQIIIII', t_ns, cam_seq, w, h, stride, 0, len(img))
    head += struct.pack('<I', crc32c(left + right))
    head += struct.pack('<I', crc32c(head))
    assert len(head) == 96
    return head + left + right

header = b'FCFRAMES' + struct.pack('<II', 1, 0)
data = header + record(0, 1_000_000) + record(1, 34_333_333)
open('fuzz/corpus/session/frames_two.bin', 'wb').write(data)
open('fuzz/corpus/session/frames_truncated.bin', 'wb').write(data[:-40])
