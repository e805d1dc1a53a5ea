#!/usr/bin/python3
"""Decodes a candump -L log with a DBC file through canmatrix (Debian's python3-canmatrix).

Usage: /usr/bin/python3 dbc_decode_candump.py FILE.dbc CANDUMP.log
Prints one line per frame whose id the DBC describes:  <id hex> <signal>=<raw> ...
(raw integer values; the C++ test compares them with its own decoder). Exit status 3 when
canmatrix cannot be imported (the caller reports the check as skipped).
"""
import sys
import warnings

warnings.filterwarnings("ignore")
try:
    import canmatrix
    import canmatrix.formats
except ImportError as e:  # pragma: no cover - environment check
    print("canmatrix not importable: %s" % e, file=sys.stderr)
    sys.exit(3)


def main():
    db = canmatrix.formats.loadp_flat(sys.argv[1])
    with open(sys.argv[2]) as log:
        for line in log:
            # "(1699999999.123456) vcan0 120#0011223344556677"
            parts = line.split()
            if len(parts) < 3 or "#" not in parts[2]:
                continue
            ident, payload = parts[2].split("#", 1)
            frame = db.frame_by_id(canmatrix.ArbitrationId(int(ident, 16)))
            if frame is None:
                continue
            decoded = frame.decode(bytearray.fromhex(payload))
            fields = " ".join("%s=%d" % (name, int(sig.raw_value)) for name, sig in decoded.items())
            print("%03x %s" % (int(ident, 16), fields))


if __name__ == "__main__":
    main()
