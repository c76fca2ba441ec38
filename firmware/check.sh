#!/usr/bin/env bash
# Builds the reference firmware, runs it in simavr for a few seconds, and writes what the sketch
# printed on UART0 (Serial), one protocol line per line, to a file; then prints that file.
# Then plays the scripted host session firmware/sim/session.txt against the firmware (through
# the small libsimavr harness firmware/sim/uart_session.c) and writes the firmware's answers to
# session.txt beside it.
#
#   firmware/check.sh [OUT]        OUT defaults to firmware/sonarmap_robot/build-mega-atmega2560/uart0.txt
#   SIMAVR_SECONDS=5               how long the plain simavr run lasts (wall-clock)
#
# Then:
#   SONARMAP_FIRMWARE_UART=OUT SONARMAP_FIRMWARE_SESSION=<dir of OUT>/session.txt \
#     cargo test -p sonarmap-core --test protocol
# checks that the first line is a valid HELLO for 12 sonars and that the firmware answers the
# session as docs/protocol.md says.
#
# Installs missing Debian packages (arduino-mk gcc-avr avr-libc arduino-core-avr simavr
# libsimavr-dev gcc) with apt-get when run as root. Exit status: 0 when the first captured line
# starts with "$HELLO," and the session ran.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
sketch="$here/sonarmap_robot"
build="$sketch/build-mega-atmega2560"
out="${1:-$build/uart0.txt}"
seconds="${SIMAVR_SECONDS:-5}"

log() { printf 'check.sh: %s\n' "$*" >&2; }

missing=()
for pkg in arduino-mk gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev gcc; do
  if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$pkg")
  fi
done
if ((${#missing[@]})); then
  if [[ $(id -u) -ne 0 ]]; then
    log "missing packages: ${missing[*]} (run: sudo apt-get install -y ${missing[*]})"
    exit 2
  fi
  log "installing ${missing[*]}"
  t0=$SECONDS
  DEBIAN_FRONTEND=noninteractive apt-get update -qq >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >&2
  log "installed in $((SECONDS - t0)) s"
fi

t0=$SECONDS
make -s -C "$sketch" >"$build.make.log" 2>&1 || { cat "$build.make.log" >&2; log "build failed"; exit 1; }
log "built in $((SECONDS - t0)) s"
# Arduino.mk names the image after the sketch folder, with a trailing underscore.
hex="$(ls "$build"/*.hex | grep -v eep | head -n1)"
[[ -f "$hex" ]] || { log "no .hex in $build"; exit 1; }

raw="$build/simavr.stderr"
rc=0
timeout "$seconds" simavr -m atmega2560 -f 16000000 "$hex" >"$build/simavr.stdout" 2>"$raw" || rc=$?
# timeout's 124 is the normal end: the firmware runs forever.
if [[ $rc -ne 0 && $rc -ne 124 ]]; then
  cat "$build/simavr.stdout" "$raw" >&2
  log "simavr failed with status $rc"
  exit 1
fi

# simavr 1.6 logs UART0 on stderr: one log line per LF, wrapped in green colour codes, with every
# byte below 0x20 (the CR and LF) shown as '.'. Keep those lines, drop the colour codes and the
# dots after the checksum.
mkdir -p "$(dirname "$out")"
sed -n -e '/\x1b\[32m/{s/\x1b\[[0-9;]*m//g;s/\(\*[0-9A-Fa-f][0-9A-Fa-f]\)\.*$/\1/;p}' "$raw" >"$out"
log "simavr ran ${seconds} s; UART0 capture: $out ($(wc -l <"$out") lines)"
cat "$out"

first="$(head -n1 "$out")"
if [[ "$first" != '$HELLO,'* ]]; then
  log "the first line is not a HELLO: '$first'"
  exit 1
fi

# The scripted session: simulated time, so it is the same on every machine.
harness="$build/uart_session"
gcc -O2 -Wall -Wextra -I/usr/include/simavr -o "$harness" "$here/sim/uart_session.c" -lsimavr
session="$(dirname "$out")/session.txt"
elf="${hex%.hex}.elf"
t0=$SECONDS
"$harness" "$elf" "$here/sim/session.txt" 6000 "$session" >"$build/uart_session.log" 2>&1 \
  || { cat "$build/uart_session.log" >&2; log "session failed"; exit 1; }
log "session (6 simulated s, $((SECONDS - t0)) s): $session ($(wc -l <"$session") lines)"
tr -d '\r' <"$session"
