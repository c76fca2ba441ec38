#!/usr/bin/env python3
"""Where a wasm module's code goes: function body sizes from its name section, summed by crate.

Usage: python3 bench/wasm_size.py MODULE.wasm [--top N] [--match REGEX]

Run it on the wasm-bindgen output before wasm-opt (wasm-opt drops the names), for example:
  wasm-bindgen --target web --out-dir /tmp/wb \
      target/web/wasm32-unknown-unknown/wasm-release/sonarmap_wasm.wasm
  python3 bench/wasm_size.py /tmp/wb/sonarmap_wasm_bg.wasm
Prints the data section's size, the code's, bytes per crate (the first path segment of each
function's demangled name), and the largest functions (those matching REGEX with --match).
"""
import argparse
import collections
import re


def leb(b, i):
    r = s = 0
    while True:
        x = b[i]
        i += 1
        r |= (x & 0x7F) << s
        s += 7
        if x < 0x80:
            return r, i


def sections(data):
    i = 8
    while i < len(data):
        sid = data[i]
        size, i = leb(data, i + 1)
        yield sid, i, size
        i += size


def imported_functions(data, off):
    n, j = leb(data, off)
    count = 0
    for _ in range(n):
        for _ in range(2):  # module and field names
            l, j = leb(data, j)
            j += l
        kind = data[j]
        j += 1
        if kind == 0:  # function: type index
            _, j = leb(data, j)
            count += 1
        elif kind == 1:  # table: element type, limits
            j += 1
            flags, j = leb(data, j)
            _, j = leb(data, j)
            if flags & 1:
                _, j = leb(data, j)
        elif kind == 2:  # memory: limits
            flags, j = leb(data, j)
            _, j = leb(data, j)
            if flags & 1:
                _, j = leb(data, j)
        elif kind == 3:  # global: type, mutability
            j += 2
        else:
            raise SystemExit(f"unknown import kind {kind}")
    return count


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("module")
    ap.add_argument("--top", type=int, default=30)
    ap.add_argument("--match")
    a = ap.parse_args()
    data = open(a.module, "rb").read()
    n_imports, bodies, names, data_size = 0, [], {}, 0
    for sid, off, size in sections(data):
        if sid == 2:
            n_imports = imported_functions(data, off)
        elif sid == 10:
            n, j = leb(data, off)
            for _ in range(n):
                l, j = leb(data, j)
                bodies.append(l)
                j += l
        elif sid == 11:
            data_size = size
        elif sid == 0:
            l, j = leb(data, off)
            if data[j:j + l] != b"name":
                continue
            j += l
            while j < off + size:
                kind = data[j]
                sub, j = leb(data, j + 1)
                if kind == 1:
                    n, k = leb(data, j)
                    for _ in range(n):
                        idx, k = leb(data, k)
                        l, k = leb(data, k)
                        names[idx] = data[k:k + l].decode("utf8", "replace")
                        k += l
                j += sub
    if not names:
        raise SystemExit("no function names: run this before wasm-opt")
    print(f"data section {data_size} bytes, code {sum(bodies)} bytes in {len(bodies)} functions")
    by_crate = collections.Counter()
    funcs = []
    for i, size in enumerate(bodies):
        name = names.get(i + n_imports, "?")
        m = re.match(r"<?([a-z_][a-z0-9_]*)(\[[0-9a-f]+\])?::", name)
        by_crate[m.group(1) if m else "(other)"] += size
        funcs.append((size, name))
    for crate, size in by_crate.most_common(a.top):
        print(f"{size:9d}  {crate}")
    print("--- largest functions" + (f" matching {a.match}" if a.match else ""))
    chosen = [f for f in sorted(funcs, reverse=True) if not a.match or re.search(a.match, f[1])]
    total = sum(s for s, _ in chosen)
    for size, name in chosen[: a.top]:
        print(f"{size:9d}  {name[:160]}")
    if a.match:
        print(f"{total:9d}  in all, {len(chosen)} functions")


if __name__ == "__main__":
    main()
