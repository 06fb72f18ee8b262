"""Checksums used by the device protocols (table-driven, stdlib only)."""

from __future__ import annotations


def _table_reflected16(poly_reflected: int) -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = (crc >> 1) ^ poly_reflected if crc & 1 else crc >> 1
        table.append(crc)
    return tuple(table)


def _table_msb8(poly: int) -> tuple[int, ...]:
    table = []
    for byte in range(256):
        crc = byte
        for _ in range(8):
            crc = ((crc << 1) ^ poly) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
        table.append(crc)
    return tuple(table)


_ARC = _table_reflected16(0xA001)  # CRC-16/ARC: poly 0x8005 reflected, init 0
_CRC8 = _table_msb8(0x07)  # CRC-8 (SMBus): poly 0x07, init 0, no reflection


def crc16_arc(data: bytes | bytearray | memoryview, crc: int = 0) -> int:
    """CRC-16/ARC (poly 0x8005 reflected, init 0, no final xor); check = 0xBB3D."""
    for b in data:
        crc = (crc >> 8) ^ _ARC[(crc ^ b) & 0xFF]
    return crc


def crc8_07(data: bytes | bytearray | memoryview, crc: int = 0) -> int:
    """CRC-8 with poly 0x07, init 0x00, no reflection. check('123456789') = 0xF4."""
    for b in data:
        crc = _CRC8[crc ^ b]
    return crc
