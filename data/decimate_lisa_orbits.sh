#!/bin/sh
# Makes data/lisa-keplerian-2yr-6h.csv from shared/data/lisa-keplerian-2yr.csv (hourly, made by
# make_lisa_orbits.py): keeps the two comment/header lines and every sixth row (t = 0, 6 h, ...).
# The orbit content is at yearly harmonics, far below the 6-hourly Nyquist frequency.
# Usage: sh data/decimate_lisa_orbits.sh path/to/lisa-keplerian-2yr.csv > data/lisa-keplerian-2yr-6h.csv
set -e
awk 'NR <= 2 { print; next } (NR - 3) % 6 == 0 { print }' "$1"
