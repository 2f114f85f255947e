"""Writes the Modbus request fuzzer's seed corpus (hal/plc/modbus_request_fuzz.cc): small valid
request streams, TCP and RTU, for every function the responder answers (3, 4, 6, 16) and a few it
refuses (1, 5, 23, 43), inside and past the register image, with writes allowed and not.
Each file is one set-up byte (bit 0: RTU, bit 1: writes allowed, bits 2-5: records - 1,
bits 6-7: word order) and the bytes a client sends. Usage: /usr/bin/python3 make_modbus_seeds.py DIR"""
import os
import struct
import sys


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "plc"))
from peer import crc16  # noqa: E402  (the Modbus test peers' CRC)


def read(fc: int, address: int, count: int) -> bytes:
    return struct.pack(">BHH", fc, address, count)


def write_single(address: int, value: int) -> bytes:
    return struct.pack(">BHH", 6, address, value)


def write_multiple(address: int, values: list) -> bytes:
    return struct.pack(">BHHB", 16, address, len(values), 2 * len(values)) + struct.pack(f">{len(values)}H", *values)


# PDUs of one client session: the handshake's words, the result block, the last word of a
# 16-record image, past the image, the control block's writes (trigger enable, trigger, ack,
# class filter), a reserved bit, writes outside the control block, and refused functions.
SESSION = [
    read(3, 0, 49), read(4, 10, 12), read(3, 1000, 104), read(4, 3000 + 16 * 120 - 1, 1),
    read(3, 4920, 125), read(3, 65535, 1), read(3, 0, 0), read(4, 0, 126),
    write_single(0, 1), write_single(0, 3), write_multiple(0, [1, 0x1FF]), write_single(0, 5),
    write_single(1, 0x200), write_single(0, 0x10), write_multiple(2, [0]), write_single(40, 7),
    struct.pack(">BHH", 1, 0, 8), struct.pack(">BHH", 5, 0, 0xFF00),
    struct.pack(">BHHHHB", 23, 0, 2, 0, 1, 2) + b"\x00\x01", b"\x2b\x0e\x01\x00",
]


def tcp(pdus: list, unit: int = 1) -> bytes:
    return b"".join(struct.pack(">HHHB", tid, 0, len(p) + 1, unit) + p for tid, p in enumerate(pdus, start=1))


def rtu(pdus: list, slave: int = 1) -> bytes:
    return b"".join(bytes([slave]) + p + crc16(bytes([slave]) + p) for p in pdus)


def setup(rtu_line: bool, writes: bool, records: int = 16, order: int = 0) -> bytes:
    return bytes([int(rtu_line) | int(writes) << 1 | (records - 1) << 2 | order << 6])


def main(out: str) -> None:
    os.makedirs(out, exist_ok=True)
    seeds = {
        "tcp-session": setup(False, True) + tcp(SESSION),
        "tcp-read-only": setup(False, False, 4, 1) + tcp(SESSION[:8] + SESSION[8:12]),
        "tcp-one-record": setup(False, True, 1, 3) + tcp([read(3, 3000, 120), read(3, 3120, 1), write_single(1, 3)]),
        "tcp-write-multiple": setup(False, True) + tcp([write_multiple(0, [1, 2]), read(3, 0, 2)], unit=255),
        "rtu-session": setup(True, True) + rtu(SESSION[:19]),  # 43 has no length RTU can frame
        "rtu-read-only": setup(True, False, 2, 2) + rtu(SESSION[:12]),
        "rtu-broadcast": setup(True, True) + rtu([write_single(0, 1), write_multiple(0, [3, 0])], slave=0)
        + rtu([read(3, 10, 2)]),
        "rtu-other-slave": setup(True, True) + rtu([read(3, 0, 1)], slave=2),
    }
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)


if __name__ == "__main__":
    main(sys.argv[1])
