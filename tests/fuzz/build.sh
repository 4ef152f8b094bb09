#!/bin/sh
# build.sh OUTDIR - build the libFuzzer targets with Debian's clang:
# -fsanitize=fuzzer,address,undefined, every UBSan finding fatal, linked
# with the firmware's pure modules (firmware/logic/*.c, as an archive so
# only what a target needs is pulled in).  Run from the repository root.
set -eu
out=${1:-build/fuzz}
CC=${FUZZ_CC:-clang}
FLAGS="-std=c99 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
 -fno-omit-frame-pointer -Wall -Wextra -Werror -Ifirmware -Itests/fw/shim -Itests/fuzz"
mkdir -p "$out/logic"
objs=
for c in firmware/logic/*.c; do
    o="$out/logic/$(basename "$c" .c).o"
    # -fsanitize=fuzzer-no-link: coverage instrumentation without a second main
    $CC $(echo "$FLAGS" | sed 's/fuzzer,/fuzzer-no-link,/') -c "$c" -o "$o"
    objs="$objs $o"
done
rm -f "$out/liblogic.a"
ar rcs "$out/liblogic.a" $objs
$CC $FLAGS tests/fuzz/fuzz_deframe.c "$out/liblogic.a" -o "$out/fuzz_deframe"
$CC $FLAGS tests/fuzz/fuzz_dispatch.c tests/fuzz/fakes.c "$out/liblogic.a" -o "$out/fuzz_dispatch"
