#!/bin/sh
# The shared libraries export exactly what their public headers declare:
# every BSP_API function of the header, and nothing else (no internal
# bsp_* helper, no stray global). Usage: check_symbols.sh LIB.so HEADER
# [LIB.so HEADER]...; exits non-zero naming each difference.
set -eu
status=0
while [ $# -ge 2 ]; do
    lib=$1 header=$2
    shift 2
    tmp=$(mktemp -d)
    # declared: the name before '(' on each line that starts with BSP_API
    sed -n 's/^BSP_API[^(]*[ *]\([A-Za-z_][A-Za-z0-9_]*\)(.*/\1/p' "$header" | sort -u > "$tmp/declared"
    # exported: defined dynamic symbols of any kind
    nm -D --defined-only "$lib" | awk 'NF >= 3 { print $3 }' | sort -u > "$tmp/exported"
    extra=$(comm -13 "$tmp/declared" "$tmp/exported")
    missing=$(comm -23 "$tmp/declared" "$tmp/exported")
    if [ -n "$extra" ]; then
        echo "$lib exports what $header does not declare:" $extra
        status=1
    fi
    if [ -n "$missing" ]; then
        echo "$lib lacks what $header declares:" $missing
        status=1
    fi
    if [ $status -eq 0 ]; then
        echo "$lib: $(wc -l < "$tmp/exported") symbols, all declared in $header"
    fi
    rm -rf "$tmp"
done
exit $status
