#!/usr/bin/env bash
# Writes the README's figures, docs/figures/*.png, for the NA02 champion
# committed in generated/ (generated/src/na02_seed1.rs): one figure of each
# kind servogp draws. Run from anywhere: docs/figures/make.sh
#
# make.sh OUT writes them into OUT instead, and SERVOGP=path/to/servogp uses
# that binary instead of building one: the freshness test
# (gp/tests/it/docs_figures.rs) does both and compares the bytes.
set -euo pipefail
out=""
if [ $# -gt 0 ]; then
    mkdir -p "$1"
    out=$(cd "$1" && pwd)
fi
cd "$(dirname "$0")/../.."

if [ -n "${SERVOGP:-}" ]; then
    servogp=$SERVOGP
else
    cargo build --release --locked --bin servogp
    servogp=$PWD/target/release/servogp
fi
figures=${out:-$PWD/docs/figures}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# The champion as evolved (the module holds its simplified form only), from
# the generated crate's manifest; the figures name it by this file's name.
champion=na02_seed1.sexp
awk '/^name = "na02_seed1"$/ { found = 1 } found && /^expr = / { sub(/^expr = "/, ""); sub(/"$/, ""); print; exit }' \
    generated/controllers.toml > "$work/$champion"
test -s "$work/$champion" || { echo "make.sh: na02_seed1 not found in generated/controllers.toml" >&2; exit 1; }
cd "$work"

run() { echo "+ servogp $*" >&2; "$servogp" "$@" > /dev/null; }
run track --expr-file "$champion" --pid-ts best --out "$work/track"
run track --expr-file "$champion" --trajectory composite-a --switch-pid 0:3,11:14 --pid-ts 0.57 --out "$work/switch"
run sensitivity --expr-file "$champion" --pid-ts best --out "$work/sensitivity"
run tree --expr-file "$champion" --out "$work/tree"
run explain --expr-file "$champion" --out "$work/explain"
run pid --sweep --plot "$work/pid" --ts 0.57,2.0

install -m 644 "$work/track/track.png" "$figures"/track.png
install -m 644 "$work/switch/track.png" "$figures"/track-composite-a-switched.png
install -m 644 "$work/sensitivity/sensitivity.png" "$figures"/sensitivity.png
install -m 644 "$work/tree/tree-raw.png" "$figures"/tree-raw.png
install -m 644 "$work/tree/tree-simplified.png" "$figures"/tree-simplified.png
install -m 644 "$work/explain/explain.png" "$figures"/explain.png
install -m 644 "$work/pid/pid-sweep.png" "$figures"/pid-sweep.png
install -m 644 "$work/pid/pid-response.png" "$figures"/pid-response.png
echo "wrote $figures/*.png" >&2
