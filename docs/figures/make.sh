#!/usr/bin/env bash
# Writes the README's figures, docs/figures/*.png, for the NA02 champion
# committed in generated/ (generated/src/na02_seed1.rs): one figure of each
# kind servogp draws. Run from anywhere: docs/figures/make.sh
set -euo pipefail
cd "$(dirname "$0")/../.."

cargo build --release --locked --bin servogp
servogp=target/release/servogp
champion=generated/src/na02_seed1.rs
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

run() { echo "+ servogp $*" >&2; "$servogp" "$@" > /dev/null; }
run track --expr-file "$champion" --out "$work/track"
run track --expr-file "$champion" --trajectory composite-a --switch-pid 0:3,11:14 --out "$work/switch"
run sensitivity --expr-file "$champion" --out "$work/sensitivity"
run tree --expr-file "$champion" --out "$work/tree"
run explain --expr-file "$champion" --out "$work/explain"
run pid --sweep --plot "$work/pid" --ts 0.57,2.0

install -m 644 "$work/track/track.png" docs/figures/track.png
install -m 644 "$work/switch/track.png" docs/figures/track-composite-a-switched.png
install -m 644 "$work/sensitivity/sensitivity.png" docs/figures/sensitivity.png
install -m 644 "$work/tree/tree-raw.png" docs/figures/tree-raw.png
install -m 644 "$work/tree/tree-simplified.png" docs/figures/tree-simplified.png
install -m 644 "$work/explain/explain.png" docs/figures/explain.png
install -m 644 "$work/pid/pid-sweep.png" docs/figures/pid-sweep.png
install -m 644 "$work/pid/pid-response.png" docs/figures/pid-response.png
echo "wrote docs/figures/*.png" >&2
