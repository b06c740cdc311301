#!/usr/bin/env bash
# Regenerates the README gallery: renders every example scene to docs/gallery/NAME.png.
#   bash tools/gallery.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q
mkdir -p docs/gallery
for scene in scenes/*.ron scenes/legacy/scene3.nic scenes/legacy/pyramid.nic scenes/legacy/obj.nic; do
    name=$(basename "${scene%.*}")
    [ "$name" = "spheres-only" ] && continue
    case "$scene" in scenes/legacy/*) name="legacy-$name" ;; esac
    echo "rendering $scene"
    ./target/release/raystage render "$scene" -o "docs/gallery/$name.png" -q
done
