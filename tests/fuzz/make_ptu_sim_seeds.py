#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_ptu_sim (tests/fuzz/corpus/fuzz_ptu_sim/).

One-off: python3 tests/fuzz/make_ptu_sim_seeds.py tests/fuzz
An input is the bytes sent, in chunks, followed by what FuzzedDataProvider takes from the end:
the link (last byte, bit 0: 1 = TCP, 0 = RTU), then two bytes per chunk for its length (1..300).
"""
import os
import struct
import sys


def crc16(b):
    crc = 0xFFFF
    for x in b:
        crc ^= x
        for _ in range(8):
            crc = (crc >> 1) ^ 0xA001 if crc & 1 else crc >> 1
    return crc


def mbap(tid, pdu, unit=1, protocol=0, length=None):
    return struct.pack(">HHHB", tid, protocol, len(pdu) + 1 if length is None else length, unit) + pdu


def rtu(addr, pdu):
    f = bytes([addr]) + pdu
    return f + struct.pack("<H", crc16(f))


def read(fc, addr, qty):
    return struct.pack(">BHH", fc, addr, qty)


def int32s(addr, values):
    data = b"".join(struct.pack(">i", v) for v in values)
    return struct.pack(">BHHB", 0x10, addr, 2 * len(values), len(data)) + data


ENABLE = bytes([0x0F, 0, 0, 0, 2, 1, 3])


def seed(tcp, chunks):
    control = bytearray()
    for c in chunks:
        assert 1 <= len(c) <= 300
        control += bytes([(len(c) - 1) >> 8, (len(c) - 1) & 0xFF])
    tail = bytes([1 if tcp else 0]) + bytes(control)
    return b"".join(chunks) + tail[::-1]


def frames(tcp, pdus):
    return [mbap(i + 1, p) if tcp else rtu(1, p) for i, p in enumerate(pdus)]


def main():
    out = os.path.join(sys.argv[1] if len(sys.argv) > 1 else ".", "corpus", "fuzz_ptu_sim")
    os.makedirs(out, exist_ok=True)
    move = [ENABLE, int32s(4, [9000, 9000]), int32s(0, [15000, -2000]), int32s(4, [3000]),
            read(0x04, 0, 6), bytes([0x05, 0, 2, 0xFF, 0]), read(0x03, 0, 8)]
    reads = [read(0x01, 0, 8), read(0x02, 0, 8), read(0x03, 0, 8), read(0x04, 0, 8),
             bytes([0x17, 0, 0, 0, 4, 0, 4, 0, 2, 4, 0, 0, 0x23, 0x28])]
    refused = [read(0x04, 8, 1), read(0x03, 0, 0), bytes([0x05, 0, 0, 0x12, 0x34]), ENABLE,
               int32s(0, [20000]), bytes([0x05, 0, 4, 0xFF, 0]), int32s(2, [-4600]),
               bytes([0x10, 0, 0, 0, 2, 2, 0, 1]), bytes([0x08, 0, 0, 0x12, 0x34]), bytes([0x11]),
               bytes([0x2B, 0x0E, 1, 0]), read(0x83, 0, 2), bytes([0x90, 1])]
    seeds = {}
    for tcp, name in ((True, "tcp"), (False, "rtu")):
        for what, pdus in (("move", move), ("reads", reads), ("refused", refused)):
            fs = frames(tcp, pdus)
            seeds[f"{name}_{what}"] = seed(tcp, fs)
            seeds[f"{name}_{what}_pipelined"] = seed(tcp, [b"".join(fs)[i:i + 300] for i in range(0, len(b"".join(fs)), 300)])
        one = frames(tcp, [read(0x04, 0, 2)])[0]
        seeds[f"{name}_byte_at_a_time"] = seed(tcp, [one[i:i + 1] for i in range(len(one))])
    seeds["tcp_protocol_id_1"] = seed(True, [mbap(1, bytes([0x05, 0, 0, 0xFF, 0]), protocol=1), mbap(2, read(1, 0, 2))])
    seeds["tcp_length_out_of_range"] = seed(True, [mbap(1, read(4, 0, 2), length=300)])
    seeds["tcp_length_mismatch"] = seed(True, [mbap(1, read(4, 0, 2) + b"\xaa"), mbap(2, read(4, 0, 2)[:4])])
    seeds["tcp_other_units"] = seed(True, [mbap(1, ENABLE, unit=7), mbap(2, read(1, 0, 2), unit=0xFF),
                                           mbap(3, read(1, 0, 2), unit=0)])
    bad = bytearray(rtu(1, bytes([0x05, 0, 0, 0xFF, 0])))
    bad[-1] ^= 1
    seeds["rtu_crc_address_broadcast"] = seed(False, [bytes(bad), rtu(2, bytes([0x05, 0, 0, 0xFF, 0])),
                                                     rtu(0, bytes([0x05, 0, 1, 0xFF, 0])), rtu(1, read(1, 0, 2))])
    for name, data in seeds.items():
        with open(os.path.join(out, name), "wb") as f:
            f.write(data)
    print(f"{len(seeds)} seeds in {out}")


if __name__ == "__main__":
    main()
