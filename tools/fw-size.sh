#!/bin/sh
# Print the firmware's size report and fail if flash or static RAM is over its limit.
# Usage: fw-size.sh ELF FLASH_LIMIT RAM_LIMIT
set -eu
elf=$1; flash_limit=$2; ram_limit=$3
avr-size -A "$elf" | awk -v fl="$flash_limit" -v rl="$ram_limit" '
    $1 == ".text"   { text = $2 }
    $1 == ".data"   { data = $2 }
    $1 == ".bss"    { bss = $2 }
    $1 == ".noinit" { noinit = $2 }
    $1 == ".eeprom" { eeprom = $2 }
    END {
        flash = text + data; ram = data + bss + noinit
        printf "size: flash %d B of %d (%.1f %%), static RAM %d B of %d (data %d, bss %d, noinit %d), eeprom %d B\n",
               flash, fl, 100.0 * flash / fl, ram, rl, data, bss, noinit, eeprom
        if (flash > fl) { print "size: FLASH OVER LIMIT" > "/dev/stderr"; exit 1 }
        if (ram > rl)   { print "size: STATIC RAM OVER LIMIT" > "/dev/stderr"; exit 1 }
    }'
